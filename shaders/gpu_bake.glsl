#version 430
// GPU bake (issue 5): rasterize spherical 4-1 pieces into the sphere map.
//
// Geometry: per spherical triangle, a fan over the convex hull of its projected, tessellated
// boundary arcs (disk coordinates, conventions §1), grown by a margin so that it covers every
// texel the triangle claims. For each covered texel the fragment shader takes k x k sub-samples;
// each rebuilds its view-space normal from its disk position, tests it against the triangle's
// three edge planes, picks the piece (corner k when n·gk > 0, else the centre), maps it by the
// piece's homography -- the exact gnomonic barycentrics w ∝ (n·(b×c), n·(c×a), n·(a×b)) applied
// to the planar piece -- and samples the source bilinearly (4 taps, texelFetch, float texture).
// The mean is the triangle's premultiplied layer value (rgb·α, α) at that texel, composited
// "over" the earlier triangles by blending, as litsphere.core.bake does.
//
// Everything up to the source taps runs in double precision with the core's formulas, so that
// sub-samples on the silhouette, on a triangle's edge or on the image border are in or out
// exactly as in the numpy bake (float32 would flip some of them).
//
// Per-triangle data (std430 SSBO of dvec4, 18 per triangle), from litsphere.core.capture:
//   [0..2]        unit edge planes e0..e2: inside when n·ek >= -slack for all k
//   [3..5]        piece planes g0..g2
//   [6 + 3p + c]  column c of the homography H_p of piece p: the planar point is
//                 (n·H0, n·H1) / (n·H2), in source pixels (origin top-left, y down)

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

layout(std430, binding = 0) readonly buffer Triangles { dvec4 tri[]; };
uniform sampler2D u_source;      // rgb (linear or sRGB-encoded, see the colour knob) + alpha
uniform ivec2 u_source_size;     // (W, H)
uniform vec2 u_target_size;      // framebuffer size in texels (R, R)
uniform int u_supersample;       // k: k x k sub-samples per texel
uniform float u_slack;           // inside-test slack (TOL.inside_slack)
uniform int u_nearest;           // 1: nearest-pixel source filter, 0: bilinear

vec4 tap(ivec2 p) {
    // Row 0 of the uploaded texture is the top row of the image; taps clamp to the edge.
    vec4 t = texelFetch(u_source, clamp(p, ivec2(0), u_source_size - 1), 0);
    return vec4(t.rgb * t.a, t.a);
}

// Premultiplied sample at a point in source pixels (pixel (0,0) centre at (0.5, 0.5)), as
// litsphere.core.sampling: a point outside [0, W] x [0, H] samples nothing (a hole).
vec4 sample_source(dvec2 p) {
    if (!(p.x >= 0.0LF && p.y >= 0.0LF && p.x <= double(u_source_size.x) && p.y <= double(u_source_size.y))) {
        return vec4(0.0);
    }
    if (u_nearest != 0) {
        return tap(ivec2(floor(p)));
    }
    dvec2 q = p - 0.5LF;
    dvec2 q0 = floor(q);
    vec2 f = vec2(q - q0);
    ivec2 i0 = ivec2(q0);
    vec4 c00 = tap(i0);
    vec4 c10 = tap(i0 + ivec2(1, 0));
    vec4 c01 = tap(i0 + ivec2(0, 1));
    vec4 c11 = tap(i0 + ivec2(1, 1));
    return mix(mix(c00, c10, f.x), mix(c01, c11, f.x), f.y);
}

// Premultiplied sample of triangle v_tri at texel coordinates (column from the left, row from
// the top, conventions §1); vec4(0) where the triangle does not claim the point.
vec4 sample_triangle(double col, double row) {
    double r = double(u_target_size.x);
    double x = 2.0LF * (col / r) - 1.0LF;
    double y = 1.0LF - 2.0LF * (row / r);
    double rr = y * y + x * x;
    if (rr > 1.0LF) {
        return vec4(0.0);
    }
    dvec3 n = dvec3(x, y, sqrt(1.0LF - rr));
    int o = v_tri * 18;
    double slack = double(u_slack);
    if (dot(n, tri[o].xyz) < -slack || dot(n, tri[o + 1].xyz) < -slack || dot(n, tri[o + 2].xyz) < -slack) {
        return vec4(0.0);
    }
    int piece = 3;
    for (int k = 2; k >= 0; --k) {
        if (dot(n, tri[o + 3 + k].xyz) > 0.0LF) {
            piece = k;
        }
    }
    int h = o + 6 + 3 * piece;
    double hw = dot(n, tri[h + 2].xyz);
    if (!(hw > 0.0LF)) {
        return vec4(0.0);
    }
    return sample_source(dvec2(dot(n, tri[h].xyz), dot(n, tri[h + 1].xyz)) / hw);
}

void main() {
    // Texel (i, j): gl_FragCoord.xy = (i + 0.5, R - j - 0.5), GL's rows running bottom-up.
    double i = double(gl_FragCoord.x) - 0.5LF;
    double j = double(u_target_size.y) - double(gl_FragCoord.y) - 0.5LF;
    double k = double(u_supersample);
    vec4 acc = vec4(0.0);
    for (int sy = 0; sy < u_supersample; ++sy) {
        for (int sx = 0; sx < u_supersample; ++sx) {
            acc += sample_triangle(i + (double(sx) + 0.5LF) / k, j + (double(sy) + 0.5LF) / k);
        }
    }
    acc /= float(u_supersample * u_supersample);
    if (acc.a <= 0.0 && acc.r <= 0.0 && acc.g <= 0.0 && acc.b <= 0.0) {
        discard;
    }
    f_colour = clamp(acc, 0.0, 1.0);
}

#endif
