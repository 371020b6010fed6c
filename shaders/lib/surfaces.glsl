// The implicit surfaces, one function pair per surface: the field and its analytic gradient.
// Each field is f = lhs - rhs of the paper's equation, up to a positive factor chosen so that
// |f| is close to a distance near the surface; the signs follow the equations.
// The SURFACE_* ids are injected from raymarch/model/surfaces.py (raymarch.gl.ids).
#include "common.glsl"

// The host compiles one program per surface (and output, tracer, pattern on or off) with
// SURFACE_FIXED (OUTPUT_FIXED, TRACER_FIXED, TEXTURE_FIXED) defined: llvmpipe runs the body of
// an if even when a uniform makes it false, so a branch left to a uniform costs as much as
// taking it. Compiled in, the unused code is gone.
#ifdef SURFACE_FIXED
const int u_surface = SURFACE_FIXED;
#else
uniform int   u_surface;
#endif
uniform float u_power;       // lame: p
uniform bool  u_power_inf;   // lame: p = infinity, the cube

// ---- sham Schwarz: cos x + cos y + cos z = c
float field_schwarz(vec3 p) {
    return cos(p.x) + cos(p.y) + cos(p.z) - u_level;
}
vec3 gradient_schwarz(vec3 p) {
    return -sin(p);
}
// Hart (1996): |grad f| = |sin p| <= sqrt 3.
float hart_step_schwarz(vec3 p, float g) {
    return abs(g) / sqrt(3.0);
}

// ---- triple cos: cos kx + cos ky + cos kz = 2 + cos(s pi) - floor(s) h, k = s pi / r.
// With cos a - 1 = -2 sin^2(a/2) and a division by k^2/2 the field becomes
//   F = S(r)^2 - S(x)^2 - S(y)^2 - S(z)^2 + 2 floor(s) h / k^2,   S(u) = sin(k u / 2) / (k / 2),
// which has no cancellation for small s and tends to r^2 - |p|^2 (the limit sphere) at s = 0.
float triple_cos_k() { return u_squareness * PI / u_radius; }
vec3 half_sines(vec3 p, float k) {
    return p * vec3(sinc(0.5 * k * p.x), sinc(0.5 * k * p.y), sinc(0.5 * k * p.z));
}
float triple_cos_offset(float k) {
    float sr = u_radius * sinc(0.5 * k * u_radius);
    float gate = u_squareness >= 1.0 ? 1.0 : 0.0;
    return sr * sr + (k > 0.0 ? 2.0 * gate * u_overshoot / (k * k) : 0.0);
}
float field_triple_cos(vec3 p) {
    float k = triple_cos_k();
    vec3 s = half_sines(p, k);
    return triple_cos_offset(k) - dot(s, s);
}
vec3 gradient_triple_cos(vec3 p) {
    float k = triple_cos_k();
    return -2.0 * half_sines(p, k) * cos(0.5 * k * p);
}
// |dF/dx_i| = 2 |sin(k x_i)| / k <= 2 min(1/k, |x_i|): globally 2 sqrt(3) / k, and within a
// step d of p at most 2 (|p| + sqrt(3) d), which stays finite as s -> 0. Take the larger step.
float hart_step_triple_cos(vec3 p, float g) {
    float a = abs(g);
    float k = triple_cos_k();
    float r = length(p);
    float local_step = (sqrt(r * r + 2.0 * sqrt(3.0) * a) - r) / (2.0 * sqrt(3.0));
    return max(local_step, a * k / (2.0 * sqrt(3.0)));
}

// ---- Lame: |x|^p + |y|^p + |z|^p = r^p, traced as ||p||_p - r (a distance bound).
// The norm is taken as m ||p/m||_p with m the largest |coordinate|, so big p cannot overflow.
float field_lame(vec3 p) {
    vec3 a = abs(p);
    float m = max(a.x, max(a.y, a.z));
    if (u_power_inf || m == 0.0) return m - u_radius;
    vec3 q = max(a / m, vec3(1e-30));
    vec3 qp = pow(q, vec3(u_power));
    return m * pow(qp.x + qp.y + qp.z, 1.0 / u_power) - u_radius;
}
vec3 gradient_lame(vec3 p) {
    vec3 a = abs(p);
    float m = max(a.x, max(a.y, a.z));
    if (u_power_inf) {
        // The cube's normal: the axis of the largest coordinate.
        vec3 axis = a.x >= max(a.y, a.z) ? vec3(1, 0, 0) : (a.y >= a.z ? vec3(0, 1, 0) : vec3(0, 0, 1));
        return axis * sign(p);
    }
    if (m == 0.0) return vec3(0.0);
    vec3 q = max(a / m, vec3(1e-30));
    float norm = pow(dot(pow(q, vec3(u_power)), vec3(1.0)), 1.0 / u_power);
    return sign(p) * pow(q / norm, vec3(u_power - 1.0));
}

// ||.||_p has Lipschitz constant 1 for p >= 2 and 3^(1/p - 1/2) below.
float hart_step_lame(vec3 p, float g) {
    float lipschitz = (u_power_inf || u_power >= 2.0) ? 1.0 : pow(3.0, 1.0 / u_power - 0.5);
    return abs(g) / lipschitz;
}

// ---- mucube {4,6|4}: the square faces between two congruent "jungle gyms" of cubes of side pi.
// The cube centred at pi (a, b, c) (a, b, c integers) is on the positive side when at most one
// of a, b, c is odd, like f > 0 of cos x + cos y + cos z at its centre. Those cubes make the rods
// |y|, |z| <= pi/2 (mod 2 pi) along x, and likewise along y and z; the negative side is the same
// rods shifted by (pi, pi, pi). f is the exact signed distance to the faces between the two
// sides (the distance to the other side's rods), positive on the positive side: Lipschitz 1.
// Signed distance to the nearest rod of a family in its cross-section (u, v), and its gradient.
vec3 mucube_rod(vec2 uv, float offset) {
    vec2 q = mod(uv - offset + PI, 2.0 * PI) - PI;  // relative to the nearest rod's axis
    vec2 d = abs(q) - 0.5 * PI;
    vec2 outside = max(d, vec2(0.0));
    float len = length(outside);
    vec2 toward = vec2(q.x >= 0.0 ? 1.0 : -1.0, q.y >= 0.0 ? 1.0 : -1.0);
    if (len > 0.0) return vec3(len, toward * outside / len);
    return d.x >= d.y ? vec3(d.x, toward.x, 0.0) : vec3(d.y, 0.0, toward.y);
}
// The nearest rod of one family (offset 0: positive side, pi: negative): (distance, gradient).
vec4 mucube_family(vec3 p, float offset) {
    vec3 a = mucube_rod(p.yz, offset);  // rods along x
    vec3 b = mucube_rod(p.zx, offset);  // rods along y
    vec3 c = mucube_rod(p.xy, offset);  // rods along z
    vec4 best = vec4(a.x, 0.0, a.y, a.z);
    if (b.x < best.x) best = vec4(b.x, b.z, 0.0, b.y);
    if (c.x < best.x) best = vec4(c.x, c.y, c.z, 0.0);
    return best;
}
float field_mucube(vec3 p) {
    vec4 positive = mucube_family(p, 0.0);
    return positive.x <= 0.0 ? mucube_family(p, PI).x : -positive.x;
}
vec3 gradient_mucube(vec3 p) {
    vec4 positive = mucube_family(p, 0.0);
    return positive.x <= 0.0 ? mucube_family(p, PI).yzw : -positive.yzw;
}
// An exact signed distance: the step is |f| itself.
float hart_step_mucube(vec3 p, float g) {
    return abs(g);
}

// ---- trigonometric polynomials (docs/math.md §5): the nodal surfaces and formulas. The host
// compiles nodal_field, nodal_gradient, nodal_hessian, nodal_bounds and nodal_sample for the
// scene's polynomial (raymarch.gl.nodal) and defines NODAL_SURFACE. Sheets and solids are drawn
// through the same field, made positive inside: T - |f - c| for the sheet |f - c| < T, and
// +-(f - c) for the solid f > c or f < c.
uniform float u_solid_sign;    // solid: +1 for f > c, -1 for f < c; 0 for none

// Whether the drawn field is a sheet's T - |f - c| (the tracer's steps and the sides need to
// know; the half-width T itself stays in this file).
bool drawn_as_sheet() { return u_thickness > 0.0; }

// The direction of the ray being traced, and its bounds sum a_k |w_k . d|^n (n = 1..4):
// set once per ray by the tracer, read by every step.
vec3 g_ray_dir = vec3(0.0, 0.0, 1.0);
vec4 g_nodal_bounds = vec4(1.0);

#ifdef NODAL_SURFACE
// Sign that makes the drawn field positive inside, at a point where f - c = h.
float nodal_orientation(float h) {
    if (u_thickness > 0.0) return h >= 0.0 ? -1.0 : 1.0;
    return u_solid_sign < 0.0 ? -1.0 : 1.0;
}
float field_nodal(vec3 p) {
    float h = nodal_field(p) - u_level;
    return u_thickness > 0.0 ? u_thickness - abs(h) : nodal_orientation(h) * h;
}
vec3 gradient_nodal(vec3 p) {
    return nodal_orientation(nodal_field(p) - u_level) * nodal_gradient(p);
}
float hart_step_nodal(vec3 p, float g) {
    return abs(g) / nodal_lipschitz();
}
#endif

float field(vec3 p) {
    if (u_surface == SURFACE_SCHWARZ) return field_schwarz(p);
    if (u_surface == SURFACE_TRIPLE_COS) return field_triple_cos(p);
    if (u_surface == SURFACE_MUCUBE) return field_mucube(p);
#ifdef NODAL_SURFACE
    if (u_surface == SURFACE_NODAL) return field_nodal(p);
#endif
    return field_lame(p);
}
vec3 gradient(vec3 p) {
    if (u_surface == SURFACE_SCHWARZ) return gradient_schwarz(p);
    if (u_surface == SURFACE_TRIPLE_COS) return gradient_triple_cos(p);
    if (u_surface == SURFACE_MUCUBE) return gradient_mucube(p);
#ifdef NODAL_SURFACE
    if (u_surface == SURFACE_NODAL) return gradient_nodal(p);
#endif
    return gradient_lame(p);
}
// Hessian of the drawn field, for curvatures: exact for the sham Schwarz surface and for
// polynomials (the other surfaces have none here).
mat3 hessian(vec3 p) {
    if (u_surface == SURFACE_SCHWARZ) {
        vec3 c = -cos(p);
        return mat3(c.x, 0.0, 0.0, 0.0, c.y, 0.0, 0.0, 0.0, c.z);
    }
#ifdef NODAL_SURFACE
    if (u_surface == SURFACE_NODAL) return nodal_orientation(nodal_field(p) - u_level) * nodal_hessian(p);
#endif
    return mat3(0.0);
}
// The field, its gradient and, for the cosine family, cos(k x_i), from one set of sines and
// cosines: the tracer's higher-order steps need all three at every step.
struct Sample {
    float value;
    vec3  grad;
    vec3  cosines;  // cos(k x_i), the factors of the second derivative along a ray; for a
                    // polynomial (g'', g''', 0) along g_ray_dir
};

// The surfaces' own functions are composed here; once inlined, the compiler evaluates each
// sine and cosine they share only once.
Sample sample_field(vec3 p) {
    if (u_surface == SURFACE_SCHWARZ) return Sample(field_schwarz(p), gradient_schwarz(p), cos(p));
    if (u_surface == SURFACE_TRIPLE_COS) {
        float k = triple_cos_k();
        vec3 half_sin = 0.5 * k * half_sines(p, k);  // sin(k x / 2); cos(k x) = 1 - 2 sin^2(k x / 2)
        return Sample(field_triple_cos(p), gradient_triple_cos(p), 1.0 - 2.0 * half_sin * half_sin);
    }
#ifdef NODAL_SURFACE
    if (u_surface == SURFACE_NODAL) {
        float value;
        vec3 grad;
        vec2 along;
        nodal_sample(p, g_ray_dir, value, grad, along);
        float h = value - u_level;
        float sign_in = nodal_orientation(h);
        float drawn = u_thickness > 0.0 ? u_thickness - abs(h) : sign_in * h;
        return Sample(drawn, sign_in * grad, vec3(sign_in * along, 0.0));
    }
#endif
    return Sample(field(p), gradient(p), vec3(1.0));
}

// A step along any direction over which the field cannot change sign (Hart's bound).
float hart_step(vec3 p, float g) {
    if (u_surface == SURFACE_SCHWARZ) return hart_step_schwarz(p, g);
    if (u_surface == SURFACE_TRIPLE_COS) return hart_step_triple_cos(p, g);
    if (u_surface == SURFACE_MUCUBE) return hart_step_mucube(p, g);
#ifdef NODAL_SURFACE
    if (u_surface == SURFACE_NODAL) return hart_step_nodal(p, g);
#endif
    return hart_step_lame(p, g);
}
