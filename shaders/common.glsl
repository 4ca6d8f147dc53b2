// Colour helpers shared by the renderer's programs (included, never compiled alone).

// Linear light -> sRGB-encoded values, the exact piecewise curve (IEC 61966-2-1).
vec3 encode_srgb(vec3 linear) {
    vec3 c = clamp(linear, 0.0, 1.0);
    vec3 lo = c * 12.92;
    vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(hi, lo, vec3(lessThanEqual(c, vec3(0.0031308))));
}
