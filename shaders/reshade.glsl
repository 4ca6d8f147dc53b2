#version 330 core
// Re-shade of a frame from its lookup buffer (matcap.glsl with LOOKUP_BUFFER wrote it): one
// full-screen triangle; each sample's part id picks its lit sphere through the *current*
// assignment (id masks or a slot table), and the sphere is sampled with textureGrad at the stored uv and
// footprint, which is what texture() did in the normal pass. No mesh is drawn.
//
// Defines (from litsphere.render.reshade):
//   N_SPHERES  number of lit spheres bound (0..8): u_sphere[k] is slot k + 2
//   N_SLOTS    more than 31 parts: length of the slot table u_slots (uvec4s: 4 part ids each);
//              else one bit mask of part ids per sphere, u_mask
//   COUNT_SAMPLES  instead, the probe that counts a target's samples (see below)
//   SHADE_SAMPLES  with SAMPLES > 1: how many of them to shade (all; 1 for a draft frame while
//              the user drags: one sample per pixel, aliased edges, a quarter of the work)
//   SAMPLES    samples per pixel of the lookup buffer, as the driver made it (it may make more
//              than asked for: llvmpipe makes 4 for 2); > 1: a multisample buffer, each sample
//              shaded and quantised to sRGB8 as the sRGB multisample target of the normal pass
//              stores it, then averaged in linear light (the resolve) and encoded once

#if defined(VERTEX_SHADER)
void main() {
    // Vertices (-1,-1), (3,-1), (-1,3): one triangle covering the viewport.
    vec2 p = vec2(float((gl_VertexID & 1) << 2), float((gl_VertexID & 2) << 1)) - 1.0;
    gl_Position = vec4(p, 0.0, 1.0);
}
#endif

#if defined(FRAGMENT_SHADER) && defined(COUNT_SAMPLES)
// Probe: drawn over one pixel of a lookup target inside a samples-passed query, which counts
// the samples the driver actually gave it (it may give more than asked for).
out uvec2 f_lookup;

void main() {
    f_lookup = uvec2(0u);
}
#elif defined(FRAGMENT_SHADER)
#include "common.glsl"
#if SAMPLES > 1
uniform usampler2DMS u_lookup;
#else
uniform usampler2D u_lookup;
#endif
#if defined(N_SLOTS)
// Many parts: slot of part id i is u_slots[i / 4][i % 4]: 1 no sphere (solid grey), k + 2 the
// lit sphere u_sphere[k].
uniform uvec4 u_slots[N_SLOTS];
#define WEARS(k) (slot == uint(k + 2))
#elif N_SPHERES > 0
// At most 31 parts: bit i of u_mask[k] says that part id i wears u_sphere[k] (a uniform read
// with a constant index; a table indexed per pixel costs about 1 ms a frame on llvmpipe).
uniform uint u_mask[N_SPHERES];
#define WEARS(k) (((u_mask[k] >> id) & 1u) != 0u)
#endif
uniform vec3 u_background;  // linear light (of the 8-bit code the target is cleared to)
uniform vec3 u_solid;       // linear light
#if N_SPHERES > 0
uniform sampler2D u_sphere[N_SPHERES];  // sRGB textures: samples come back in linear light
#endif
out vec4 f_colour;

// The linear colour of one lookup sample (matcap.glsl's write_lookup: x uv as two unorm16, y
// the part id and the uv footprint as a bfloat16).
vec3 shade(uvec2 L) {
    uint id = L.y >> 16;
    if (id == 0u) {
        return u_background;
    }
#if defined(N_SLOTS)
    uint slot = u_slots[id >> 2][id & 3u];
#endif
    vec3 c = u_solid;
#if N_SPHERES > 0
    vec2 uv = vec2(uvec2(L.x >> 16, L.x & 0xFFFFu)) / 65535.0;
    float rho = uintBitsToFloat(L.y << 16);
    // Isotropic gradients of the stored footprint: the same level of detail (GL's
    // max(|dx|, |dy|) in texels) as the normal pass's texture() on a square lit sphere.
    vec2 dx = vec2(rho, 0.0);
    vec2 dy = vec2(0.0, rho);
// Constant indices only (GLSL 330 indexes sampler arrays with constant expressions).
#define TAP(k) if (WEARS(k)) { c = textureGrad(u_sphere[k], uv, dx, dy).rgb; }
    TAP(0)
#if N_SPHERES > 1
    TAP(1)
#endif
#if N_SPHERES > 2
    TAP(2)
#endif
#if N_SPHERES > 3
    TAP(3)
#endif
#if N_SPHERES > 4
    TAP(4)
#endif
#if N_SPHERES > 5
    TAP(5)
#endif
#if N_SPHERES > 6
    TAP(6)
#endif
#if N_SPHERES > 7
    TAP(7)
#endif
#endif
    return c;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
#if SAMPLES > 1
    // Each sample shaded and averaged in linear light, as the resolve of the normal pass does
    // (which also rounds each sample to its sRGB8 code first: a difference under one code, and
    // emulating it costs two pow per sample). Shading every sample unconditionally is faster
    // here than finding the distinct ones (a pixel's samples come from one fragment or two).
    vec3 sum = vec3(0.0);
    bool empty = true;
    for (int s = 0; s < SHADE_SAMPLES; ++s) {
        uvec2 L = texelFetch(u_lookup, p, s).xy;
        empty = empty && L.y == 0u;  // background: id 0 (and no footprint)
        sum += shade(L);
    }
    if (empty) {
        discard;  // background only: the target was cleared to it, as in the normal pass
    }
    f_colour = vec4(encode_srgb(sum / float(SHADE_SAMPLES)), 1.0);
#else
    uvec2 L = texelFetch(u_lookup, p, 0).xy;
    if (L.y == 0u) {
        discard;
    }
    f_colour = vec4(encode_srgb(shade(L)), 1.0);
#endif
}
#endif
