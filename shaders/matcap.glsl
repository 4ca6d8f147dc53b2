#version 330 core
// Lit-sphere ("MatCap") shading of one mesh part: each fragment looks its view-space normal up
// in the part's sphere map (conventions §1: texel row 0 at the top, +y up, +z to the viewer).
//
// Feature defines (chosen per draw by litsphere.render.features; absent ones add no code):
//   LOOKUP_PERSPECTIVE  view-direction frame per fragment (Blender Workbench / three.js), so
//                       that under a perspective camera every silhouette meets the rim
//   FLAT_NORMALS        facet normals from screen derivatives; the mesh needs no normal buffer
//   SOLID_COLOUR        a bare flat-colour draw (no normal, no texture): parts with no sphere,
//                       and the benchmark's baseline
//   PICK_ID             writes the part's integer id (the picking pass)
//   ENCODE_SRGB         the shader encodes its linear colour (single-sample frames, into plain
//                       RGBA8); without it the colour stays linear and an sRGB multisample
//                       target encodes it, so that the resolve averages in linear light
//   STICK_DETAIL        texture that sticks: u_sphere holds the lighting layer, looked up by the
//                       view-space normal; u_detail the signed detail layer (linear, RGBA16F),
//                       looked up by the normal as seen from the part's reference view
//                       (u_view_to_ref), and added (litsphere.core.shading.detail)
//   TINT                a tinted part (Blender Workbench's two-pass MatCap): the sphere texture
//                       holds the diffuse pass, a second one the specular; the colour is the
//                       diffuse times the tint plus the specular, in linear light
//                       (litsphere.render.tint)
//   TURN_LIGHT          the light turned (litsphere.core.shading.light): the two passes as with TINT,
//                       the diffuse read at the turned normal u_turn * n (past the rim: its
//                       order-4 spherical-harmonic fit u_sh, blended over 0 <= m.z < 0.1), the
//                       specular at the normal moved with the half vector, u_lobe * n
//   LOOKUP_BUFFER       the geometry pass of a re-shadable frame: instead of a colour, writes
//                       the sample's lookup (uv after the lookup, its screen footprint, the
//                       part id) into an RG32UI target; reshade.glsl shades from it later

#if defined(VERTEX_SHADER)
uniform mat4 u_modelview;   // model (mesh centre offset) then view; rigid, no scale
uniform mat4 u_projection;
in vec3 in_position;
#if !defined(FLAT_NORMALS) && !defined(SOLID_COLOUR) && !defined(PICK_ID)
in vec3 in_normal;
out vec3 v_normal;
#endif
#if defined(LOOKUP_PERSPECTIVE) || defined(FLAT_NORMALS)
out vec3 v_position;
#endif

void main() {
    vec4 p = u_modelview * vec4(in_position, 1.0);
#if !defined(FLAT_NORMALS) && !defined(SOLID_COLOUR) && !defined(PICK_ID)
    v_normal = mat3(u_modelview) * in_normal;
#endif
#if defined(LOOKUP_PERSPECTIVE) || defined(FLAT_NORMALS)
    v_position = p.xyz;
#endif
    gl_Position = u_projection * p;
}
#endif

#if defined(FRAGMENT_SHADER)
#if defined(PICK_ID)
uniform float u_id;  // part id + 1 (exact in float32 up to 2^24); 0 is the background
out float f_id;

void main() {
    f_id = u_id;
}

#else
#if defined(LOOKUP_BUFFER)
uniform uint u_part;  // part id + 1, as in the pick pass; 0 is the background (< 2^16)
out uvec2 f_lookup;

// x: uv as two unorm16 (u high); y: the part id (high 16 bits) and the uv footprint
// rho = max(|d(uv)/dx|, |d(uv)/dy|) as a bfloat16 (the top half of a float32, rounded: 0.4%,
// a mip level off by < 0.006), in uv units -- not a lod, since the lit sphere's resolution may
// change before the re-shade. The derivatives are the ones texture() takes its level of detail
// from: llvmpipe takes one per 2x2 quad, from the quad's first pixel, while its dFdx is per row
// (fine); so the first row's dx is this row's less the difference between the rows, dFdy(dx),
// and the first column's dy likewise. Where dFdx is per quad already, dFdy(dx) is 0.
void write_lookup(vec2 uv) {
    uvec2 q = uvec2(clamp(uv, 0.0, 1.0) * 65535.0 + 0.5);
    vec2 dx = dFdx(uv);
    vec2 dy = dFdy(uv);
    ivec2 odd = ivec2(gl_FragCoord.xy) & 1;
    dx -= float(odd.y) * dFdy(dx);
    dy -= float(odd.x) * dFdx(dy);
    uint rho = (floatBitsToUint(max(length(dx), length(dy))) + 0x8000u) >> 16;
    f_lookup = uvec2((q.x << 16) | q.y, (u_part << 16) | rho);
}

#else
#if defined(ENCODE_SRGB)
#include "common.glsl"
#endif
out vec4 f_colour;

// Writes a linear colour: encoded here for a plain RGBA8 target (ENCODE_SRGB), else left linear
// for the sRGB multisample target to encode.
void write_colour(vec3 linear) {
#if defined(ENCODE_SRGB)
    f_colour = vec4(encode_srgb(linear), 1.0);
#else
    f_colour = vec4(linear, 1.0);
#endif
}

#if defined(SOLID_COLOUR)
uniform vec3 u_colour;  // linear light

void main() {
    write_colour(u_colour);
}
#endif
#endif

#if !defined(SOLID_COLOUR)
#if !defined(LOOKUP_BUFFER)
uniform sampler2D u_sphere;  // sRGB texture: texture() returns linear light
#endif
#if defined(TINT) || defined(TURN_LIGHT)
uniform sampler2D u_specular;  // sRGB texture, like u_sphere
#endif
#if defined(TINT)
uniform vec3 u_tint;           // linear light
#endif
#if defined(TURN_LIGHT)
uniform mat3 u_turn;           // view normal -> the normal the captured lighting saw (Lᵀ)
uniform mat3 u_lobe;           // view normal -> the normal the captured lobe saw (Q)
uniform vec3 u_sh[25];         // the diffuse's fit, core.detail.basis order 4

// core.detail.basis(m, 4) · u_sh: P_a(x) P_b(y), a + b <= 4, then z P_a(x) P_b(y), a + b < 4.
vec3 sh_fit(vec3 m) {
    float px[5];
    float py[5];
    px[0] = 1.0; px[1] = m.x; py[0] = 1.0; py[1] = m.y;
    for (int k = 1; k < 4; ++k) {
        px[k + 1] = (float(2 * k + 1) * m.x * px[k] - float(k) * px[k - 1]) / float(k + 1);
        py[k + 1] = (float(2 * k + 1) * m.y * py[k] - float(k) * py[k - 1]) / float(k + 1);
    }
    vec3 sum = vec3(0.0);
    int i = 0;
    for (int a = 0; a <= 4; ++a) {
        for (int b = 0; b <= 4 - a; ++b) {
            sum += u_sh[i++] * (px[a] * py[b]);
        }
    }
    for (int a = 0; a < 4; ++a) {
        for (int b = 0; b < 4 - a; ++b) {
            sum += u_sh[i++] * (m.z * px[a] * py[b]);
        }
    }
    return sum;
}

vec2 disk_uv(vec3 m) {
    return vec2(0.5 + 0.5 * m.x, 0.5 - 0.5 * m.y);
}
#endif
#if defined(STICK_DETAIL)
uniform sampler2D u_detail;   // lighting + detail = the lit sphere (linear, signed)
uniform mat3 u_view_to_ref;   // view space -> the reference view's (a rotation)
#endif
#if defined(FLAT_NORMALS)
in vec3 v_position;
#else
in vec3 v_normal;
#endif
#if defined(LOOKUP_PERSPECTIVE) && !defined(FLAT_NORMALS)
in vec3 v_position;
#endif

#if defined(LOOKUP_PERSPECTIVE)
// Disk coordinates of normal n seen along I (unit, from the fragment to the eye): n expressed in
// the rotation-minimal frame that takes +z to I (as Blender's Workbench does), so n ⟂ I maps
// onto the rim.
vec2 sphere_xy(vec3 n) {
    vec3 I = normalize(-v_position);
    float a = 1.0 / (1.0 + I.z);
    float b = -I.x * I.y * a;
    vec3 b1 = vec3(1.0 - I.x * I.x * a, b, -I.x);
    vec3 b2 = vec3(b, 1.0 - I.y * I.y * a, -I.y);
    return vec2(dot(b1, n), dot(b2, n));
}
#else
// The paper's lookup: the disk point of a view-space normal is its xy.
vec2 sphere_xy(vec3 n) {
    return n.xy;
}
#endif

void main() {
#if defined(FLAT_NORMALS)
    // Always faces the viewer, whatever the winding: no flip needed.
    vec3 n = normalize(cross(dFdx(v_position), dFdy(v_position)));
#else
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) {
        n = -n;  // back faces of open meshes show their inside
    }
#endif
    vec2 xy = sphere_xy(n);
    // Disk (x right, y up) -> texture (s right, t down: row 0 of the image is uploaded first).
    vec2 uv = vec2(0.5 + 0.5 * xy.x, 0.5 - 0.5 * xy.y);
#if defined(LOOKUP_BUFFER)
    write_lookup(uv);
#else
#if defined(TURN_LIGHT)
    vec3 m = u_turn * n;
    float w = clamp(m.z / 0.1, 0.0, 1.0);
    vec3 diffuse = max(mix(sh_fit(m), texture(u_sphere, disk_uv(m)).rgb, w), vec3(0.0));
    vec3 q = u_lobe * n;
    vec3 spec = q.z >= 0.0 ? texture(u_specular, disk_uv(q)).rgb : vec3(0.0);
#if defined(TINT)
    diffuse *= u_tint;
#endif
    write_colour(diffuse + spec);
#elif defined(TINT)
    write_colour(texture(u_sphere, uv).rgb * u_tint + texture(u_specular, uv).rgb);
#elif defined(STICK_DETAIL)
    // The detail's normal as the reference view saw it. Normals facing away from that view
    // read the front hemisphere mirrored (continuous at its rim): the map has no back.
    vec3 r = u_view_to_ref * n;
    vec2 ruv = vec2(0.5 + 0.5 * r.x, 0.5 - 0.5 * r.y);
    write_colour(max(texture(u_sphere, uv).rgb + texture(u_detail, ruv).rgb, vec3(0.0)));
#else
    write_colour(texture(u_sphere, uv).rgb);
#endif
#endif
}
#endif
#endif
#endif
