#version 430
// GPU bake (issue 5): rasterize spherical 4-1 pieces into the sphere map.
//
// Geometry: per spherical triangle, a fan over the convex hull of its projected, tessellated
// boundary arcs (disk coordinates, conventions §1), grown by a margin so that it covers every
// sub-sample the triangle claims. The framebuffer is the (R k)² grid of sub-samples (k x k per
// texel); for each covered one the fragment shader rebuilds its view-space normal from its disk
// position, tests it against the triangle's three edge planes (and that it is not on the
// antipodal triangle), picks the piece (corner k when n·gk > 0, else the centre), maps it by the
// piece's homography -- the exact gnomonic barycentrics w ∝ (n·(b×c), n·(c×a), n·(a×b)) applied
// to the planar piece -- and samples the premultiplied source bilinearly (4 taps, texelFetch).
// Blending composites "over" in list order per sub-sample; the texel means are taken after
// read-back, as litsphere.core.baking.bake does (composite per sub-sample, then average).
//
// Everything up to the source taps follows the core's arithmetic -- double precision, except the
// edge tests, which the core runs in float32 -- so that sub-samples on the silhouette, on a
// triangle's edge or on the image border are in or out exactly as in the numpy bake.
//
// Per-triangle data (std430 SSBO of dvec4, 19 per triangle), from litsphere.core.geometry.capture:
//   [0..2]        unit edge planes e0..e2: inside when n·ek >= -slack for all k (float32-rounded
//                 and tested in float32, or for small triangles in float64, as the core does)
//   [3..5]        piece planes g0..g2
//   [6 + 3p + c]  column c of the homography H_p of piece p: the planar point is
//                 (n·H0, n·H1) / (n·H2), in source pixels (origin top-left, y down)
//   [18]          xyz: S0 + S1 + S2 (n on the triangle, not its antipode, when n·(S0+S1+S2) > 0);
//                 w: 1 for a small triangle (core.raster.SMALL_TRIANGLE), else 0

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
uniform sampler2D u_source;      // premultiplied rgb·α, α (SourceImage.premultiplied())
uniform ivec2 u_source_size;     // (W, H)
uniform int u_resolution;        // R: texels on a side of the sphere map
uniform int u_supersample;       // k: k x k sub-samples per texel (the framebuffer is R k wide)
uniform float u_slack;           // float32 inside-test slack (TOL.inside_slack_f32)
uniform float u_slack64;         // float64 inside-test slack for small triangles (TOL.inside_slack)
uniform int u_nearest;           // 1: nearest-pixel source filter, 0: bilinear

vec4 tap(ivec2 p) {
    // Row 0 of the uploaded texture is the top row of the image; taps clamp to the edge.
    return texelFetch(u_source, clamp(p, ivec2(0), u_source_size - 1), 0);
}

// Premultiplied sample at a point in source pixels (pixel (0,0) centre at (0.5, 0.5)), as
// litsphere.core.baking.sampling: a point outside [0, W] x [0, H] samples nothing (a hole).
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

// Premultiplied sample of triangle v_tri at disk position (x, y); vec4(0) where the triangle
// does not claim it.
vec4 sample_triangle(double x, double y) {
    double rr = y * y + x * x;
    if (!(rr <= 1.0LF)) {
        return vec4(0.0);
    }
    dvec3 n = dvec3(x, y, sqrt(max(1.0LF - rr, 0.0LF)));
    int o = v_tri * 19;
    // The edge tests as the core runs them, operation for operation (precise: no fused
    // multiply-add): in float64 with the tight slack for small triangles (flag in [18].w), else in
    // float32 on the float32-rounded planes and coordinates.
    if (tri[o + 18].w > 0.5LF) {
        for (int c = 0; c < 3; ++c) {
            dvec3 e = tri[o + c].xyz;
            precise double d = e.x * n.x + e.y * n.y;
            d = d + e.z * n.z;
            if (d < -double(u_slack64)) {
                return vec4(0.0);
            }
        }
    } else {
        vec3 n32 = vec3(n);
        for (int c = 0; c < 3; ++c) {
            vec3 e = vec3(tri[o + c].xyz);
            precise float d = e.x * n32.x + e.y * n32.y;
            d = d + e.z * n32.z;
            if (d < -u_slack) {
                return vec4(0.0);
            }
        }
    }
    // The edge planes also hold the antipodal triangle (z <= 0): only rim samples can be in it.
    if (n.z < 1e-3LF && !(dot(n, tri[o + 18].xyz) > 0.0LF)) {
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
    // Sub-sample (column fx, row fy from the top) of the (R k)² grid: texel (fx / k, fy / k),
    // offsets ((fx % k) + 0.5) / k, with the core's arithmetic: c = (i + (s + 0.5) / k) / R.
    int k = u_supersample;
    int fx = int(gl_FragCoord.x);
    int fy = u_resolution * k - 1 - int(gl_FragCoord.y);  // GL's rows run bottom-up
    double r = double(u_resolution);
    double cx = (double(fx / k) + (double(fx % k) + 0.5LF) / double(k)) / r;
    double cy = (double(fy / k) + (double(fy % k) + 0.5LF) / double(k)) / r;
    vec4 c = sample_triangle(2.0LF * cx - 1.0LF, 1.0LF - 2.0LF * cy);
    if (c.a <= 0.0 && c.r <= 0.0 && c.g <= 0.0 && c.b <= 0.0) {
        discard;
    }
    f_colour = clamp(c, 0.0, 1.0);
}

#endif
