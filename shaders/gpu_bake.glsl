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
// Per-triangle data, from litsphere.core.capture. Edges (std430, 3 dvec4 per triangle): the
// unit edge planes e0..e2, inside when n·ek >= -slack for all k, in double precision as in the
// numpy bake. Pieces (std430, 18 vec4 per triangle):
//   [0..2]  edge planes again (float; unused by the shader)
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
layout(std430, binding = 1) readonly buffer Edges { dvec4 edges[]; };  // 3 per triangle
uniform sampler2D u_source;      // rgb (linear or sRGB-encoded, see colour knob) + alpha
uniform ivec2 u_source_size;     // (W, H)
uniform vec2 u_target_size;      // framebuffer size in texels (R, R)
uniform int u_supersample;       // k: k x k sub-samples per texel
uniform float u_slack;           // inside test slack (TOL.inside_slack)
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

// Premultiplied sample of triangle v_tri at a sub-sample; vec4(0) where it does not claim it.
// ``col`` and ``row`` are texel coordinates (column from the left, row from the top, as in
// conventions §1). The disk test and z run in double precision with the core's formulas, so
// that texels at the silhouette are in or out exactly as in the numpy bake.
vec4 sample_piece(double col, double row) {
    double r = double(u_target_size.x);
    double x = 2.0LF * (col / r) - 1.0LF;
    double y = 1.0LF - 2.0LF * (row / r);
    double rr = y * y + x * x;
    if (rr > 1.0LF) {
        return vec4(0.0);
    }
    dvec3 nd = dvec3(x, y, sqrt(1.0LF - rr));
    int t = v_tri * 3;
    double slack = double(u_slack);
    if (dot(nd, edges[t].xyz) < -slack || dot(nd, edges[t + 1].xyz) < -slack
        || dot(nd, edges[t + 2].xyz) < -slack) {
        return vec4(0.0);
    }
    vec3 n = vec3(nd);
    int o = v_tri * 18;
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
    // Texel (i, j): gl_FragCoord.xy = (i + 0.5, R - j - 0.5) with GL's rows bottom-up.
    double i = double(gl_FragCoord.x) - 0.5LF;
    double j = double(u_target_size.y) - double(gl_FragCoord.y) - 0.5LF;
    double k = double(u_supersample);
    vec4 acc = vec4(0.0);
    for (int sy = 0; sy < u_supersample; ++sy) {
        for (int sx = 0; sx < u_supersample; ++sx) {
            acc += sample_piece(i + (double(sx) + 0.5LF) / k, j + (double(sy) + 0.5LF) / k);
        }
    }
    acc /= float(u_supersample * u_supersample);
    if (acc.a <= 0.0 && acc.r <= 0.0 && acc.g <= 0.0 && acc.b <= 0.0) {
        discard;
    }
    f_colour = clamp(acc, 0.0, 1.0);
}

#endif
