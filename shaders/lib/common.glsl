// Constants and small pure functions every shader may use.

const float PI = 3.14159265358979;
const float TAU = 6.28318530717959;
const float NO_LIMIT = 1e30;

// sin(a)/a, accurate for tiny a where GPU sin has only absolute accuracy.
float sinc(float a) {
    float a2 = a * a;
    return abs(a) < 0.05 ? 1.0 - a2 / 6.0 * (1.0 - a2 / 20.0) : sin(a) / a;
}

// Linear light in [0, 1] to sRGB; the host and the shaders encode colour the same way.
vec3 linear_to_srgb(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}
