// Plane curves of the paper and how to draw them: anti-aliased lines of constant pixel width
// from a distance estimate, over a background with axes and a grid.
// Every field is positive inside the curve (near the origin), like the 3D fields.
// The CURVE_* ids are injected from raymarch/model/curves.py (raymarch.gl.ids).
#include "common.glsl"

// Oblique squircle cos(kx) + cos(ky) = 1 + cos(s pi) - floor(s) h, k = s pi / r, written without
// cancellation (cos a - 1 = -2 sin^2(a/2)) and divided by k^2/2:
//   F = S(r)^2 - S(x)^2 - S(y)^2 + 2 floor(s) h / k^2,   S(u) = sin(k u / 2) / (k / 2),
// so that F tends to r^2 - x^2 - y^2 (the circle of radius r) as s -> 0, and is it at s = 0.
// Its Hessian is diag(-2 cos kx, -2 cos ky): second derivatives are at most 2 along any line.
// Returns (F, dF/dx, dF/dy).
vec3 oblique_squircle(vec2 q, float s, float r, float h) {
    float k = s * PI / r;
    vec2 half_sine = q * vec2(sinc(0.5 * k * q.x), sinc(0.5 * k * q.y));
    float sr = r * sinc(0.5 * k * r);
    float gate = s >= 1.0 ? 1.0 : 0.0;
    float offset = sr * sr + (k > 0.0 ? 2.0 * gate * h / (k * k) : 0.0);
    vec2 grad = -2.0 * half_sine * cos(0.5 * k * q);
    return vec3(offset - dot(half_sine, half_sine), grad);
}

// Lame curve |x|^p + |y|^p = r^p as r - ||q||_p (p < 0 stands for p = infinity, the square),
// with the norm taken as m ||q/m||_p, m = max |q_i|, so that large p cannot overflow.
vec3 lame_curve(vec2 q, float p, float r) {
    vec2 a = abs(q);
    float m = max(a.x, a.y);
    vec2 toward = vec2(q.x >= 0.0 ? 1.0 : -1.0, q.y >= 0.0 ? 1.0 : -1.0);
    if (p < 0.0) {
        vec2 axis = a.x >= a.y ? vec2(1.0, 0.0) : vec2(0.0, 1.0);
        return vec3(r - m, -axis * toward);
    }
    if (m == 0.0) return vec3(r, 0.0, 0.0);
    vec2 u = max(a / m, vec2(1e-30));
    float norm = pow(pow(u.x, p) + pow(u.y, p), 1.0 / p);
    vec2 grad = toward * pow(u / norm, vec2(p - 1.0));
    return vec3(r - m * norm, -grad);
}

// (F, grad F) of a curve of the given kind; params = (p or s, r, h, unused).
vec3 curve_field(int kind, vec4 params, vec2 q) {
    if (kind == CURVE_OBLIQUE) return oblique_squircle(q, params.x, params.y, params.z);
    return lame_curve(q, params.x, params.y);
}

// Diagonal of the oblique squircle's Hessian: (-2 cos kx, -2 cos ky).
vec2 oblique_hessian(vec2 q, float s, float r) {
    float k = s * PI / r;
    return -2.0 * cos(k * q);
}
vec2 curve_hessian(int kind, vec4 params, vec2 q) {
    return kind == CURVE_OBLIQUE ? oblique_hessian(q, params.x, params.y) : vec2(0.0);
}

// Distance from a point to the zero set of F from fg = (F, grad F): |F| / |grad F| (first order,
// exact for a straight line). Near an extremum of F (a Hessian of one sign, given by its diagonal)
// the second-order term along the descent direction is taken into account too: there the curve
// is a small loop or, for the oblique squircle at h = 2, a single point, which the first-order
// estimate would draw twice too big.
float curve_distance(vec3 fg, vec2 hessian) {
    float v = abs(fg.x);
    float g = length(fg.yz);
    if (g == 0.0) return v == 0.0 ? 0.0 : 1e30;
    if (hessian.x * hessian.y <= 0.0) return v / g;
    float c = (fg.x >= 0.0 ? 1.0 : -1.0) * dot(fg.yz * fg.yz, hessian) / (g * g);
    if (c <= 0.0) return v / g;
    return 2.0 * v / (g + sqrt(max(g * g - 2.0 * c * v, 0.0)));
}

// Coverage of a pixel by a line of `width` pixels at `distance` pixels from its centre
// (a one-pixel box filter across the line).
float line_coverage(float distance, float width) {
    return clamp(0.5 * width + 0.5 - distance, 0.0, 1.0);
}

// Axes through the origin and grid lines every `spacing` world units (none for spacing <= 0),
// for a pixel at world point q of size `pixel` world units.
float grid_coverage(vec2 q, float spacing, float pixel, float width) {
    if (spacing <= 0.0) return 0.0;
    vec2 cell = q / spacing;
    vec2 distance = abs(cell - floor(cell + 0.5)) * spacing / pixel;
    return max(line_coverage(distance.x, width), line_coverage(distance.y, width));
}
float axes_coverage(vec2 q, float pixel, float width) {
    return max(line_coverage(abs(q.x) / pixel, width), line_coverage(abs(q.y) / pixel, width));
}
