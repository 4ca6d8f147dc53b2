#version 430
// GPU bake (issue 5): rasterize spherical 4-1 pieces into the sphere map.
//
// Geometry: per spherical triangle, a fan over the convex hull of its projected, tessellated
// boundary arcs (disk coordinates, conventions §1), grown by a margin so it covers every texel
// the triangle claims. The fragment shader rebuilds the texel's view-space normal from its disk
// position, finds the first of the triangle's four pieces that holds it (three edge planes), takes
// the exact gnomonic barycentrics w ∝ (n·(b×c), n·(c×a), n·(a×b)), maps them to the planar
// piece and samples the source bilinearly (4 taps, texelFetch, linear-light float texture).
// Output is premultiplied (rgb·α, α) and composited "over" in list order by blending.
//
// Per-triangle data (std430 SSBO, 18 vec4 per triangle), from litsphere.core.capture:
//   [0..2]  edge planes e0..e2 (inside: n·ek >= -slack for all k), unit length
//   [3..5]  piece planes g0..g2 (corner piece k when n·gk > 0, else the centre piece 3)
//   [6 + 3p + c]  column c of the homography H_p of piece p: planar = (n·H0, n·H1) / (n·H2),
//                 in source pixels (origin top-left, y down)

#if defined VERTEX_SHADER

in vec2 in_disk;
in int in_tri;
flat out int v_tri;

void main() {
    v_tri = in_tri;
    gl_Position = vec4(in_disk, 0.0, 1.0);
}

#elif defined FRAGMENT_SHADER

flat in int v_tri;
out vec4 f_colour;

layout(std430, binding = 0) readonly buffer Pieces { vec4 pieces[]; };
uniform sampler2D u_source;      // rgb (linear or sRGB-encoded, see colour knob) + alpha
uniform ivec2 u_source_size;     // (W, H)
uniform vec2 u_target_size;      // framebuffer size in texels (R, R)
uniform int u_supersample;       // k: k x k sub-samples per texel
uniform float u_slack;           // inside test slack (TOL.inside_slack, float32 floor)
uniform int u_nearest;           // 1: nearest-pixel source filter, 0: bilinear

vec4 tap(ivec2 p) {
    // Row 0 of the uploaded texture is the top row of the image; taps clamp to the edge.
    vec4 t = texelFetch(u_source, clamp(p, ivec2(0), u_source_size - 1), 0);
    return vec4(t.rgb * t.a, t.a);
}

// Premultiplied bilinear sample at a point in source pixels (pixel (0,0) centre at (0.5,0.5)),
// as litsphere.core.sampling: a point outside [0, W] x [0, H] samples nothing (a hole).
vec4 bilinear(vec2 p) {
    if (!(p.x >= 0.0 && p.y >= 0.0 && p.x <= float(u_source_size.x) && p.y <= float(u_source_size.y))) {
        return vec4(0.0);
    }
    if (u_nearest != 0) {
        return tap(ivec2(floor(p)));
    }
    vec2 q = p - 0.5;
    vec2 f0 = floor(q);
    vec2 f = q - f0;
    ivec2 i0 = ivec2(f0);
    vec4 c00 = tap(i0);
    vec4 c10 = tap(i0 + ivec2(1, 0));
    vec4 c01 = tap(i0 + ivec2(0, 1));
    vec4 c11 = tap(i0 + ivec2(1, 1));
    return mix(mix(c00, c10, f.x), mix(c01, c11, f.x), f.y);
}

// Premultiplied sample of triangle v_tri at disk position xy; vec4(0) where it does not claim xy.
vec4 sample_piece(vec2 xy) {
    float rr = dot(xy, xy);
    if (rr > 1.0) {
        return vec4(0.0);
    }
    vec3 n = vec3(xy, sqrt(max(0.0, 1.0 - rr)));
    int o = v_tri * 18;
    if (dot(n, pieces[o].xyz) < -u_slack || dot(n, pieces[o + 1].xyz) < -u_slack
        || dot(n, pieces[o + 2].xyz) < -u_slack) {
        return vec4(0.0);
    }
    int piece = 3;
    for (int k = 2; k >= 0; --k) {
        if (dot(n, pieces[o + 3 + k].xyz) > 0.0) {
            piece = k;
        }
    }
    int h = o + 6 + 3 * piece;
    float hw = dot(n, pieces[h + 2].xyz);
    if (!(hw > 0.0)) {
        return vec4(0.0);
    }
    vec2 p = vec2(dot(n, pieces[h].xyz), dot(n, pieces[h + 1].xyz)) / hw;
    return bilinear(p);
}

// One fragment per texel and triangle: the mean of the k x k sub-samples is this triangle's
// layer value, composited "over" the earlier triangles by blending (as core.bake does).
void main() {
    vec2 corner = gl_FragCoord.xy - 0.5;  // texel's lower-left corner in GL pixels (y up)
    vec4 acc = vec4(0.0);
    for (int sy = 0; sy < u_supersample; ++sy) {
        for (int sx = 0; sx < u_supersample; ++sx) {
            vec2 at = corner + (vec2(sx, sy) + 0.5) / float(u_supersample);
            acc += sample_piece(2.0 * at / u_target_size - 1.0);
        }
    }
    acc /= float(u_supersample * u_supersample);
    if (acc.a <= 0.0 && acc.r <= 0.0 && acc.g <= 0.0 && acc.b <= 0.0) {
        discard;
    }
    f_colour = clamp(acc, 0.0, 1.0);
}

#endif
