// Sphere tracing with pluggable step rules. A step rule returns a distance along the ray over
// which the field cannot change sign. The tracer steps that far plus the hit tolerance, so a
// crossing narrower than the tolerance is the only kind it may miss, and the step that lands
// just short of the surface lands beyond it instead. Every rule here is safe on its own, so
// the largest of several is safe too.
#include "camera.glsl"
#include "surfaces.glsl"

// The TRACER_* ids are injected from raymarch/model/tracing.py: HART is the global Lipschitz
// bound (Hart 1996), DIRECTIONAL the Lipschitz bound along the ray, TAYLOR a second-order
// bound on g(t) = f(o + t d), CUBIC third order, QUARTIC the exact third derivative with a
// fourth-order bound, and FLOOR one evaluation per pixel (the benchmarks' cost floor).

#ifdef TRACER_FIXED
const int u_tracer = TRACER_FIXED;
#else
uniform int   u_tracer;
#endif
uniform int   u_max_steps;     // cap on evaluations of the field per ray
uniform int   u_refine_steps;  // bisection steps once a crossing is bracketed
uniform float u_tolerance;     // hit tolerance, relative to the distance from the eye
uniform float u_period;        // period of the lattice; 0 for a surface that does not repeat

// Positions are folded into the period cell around the origin before the cosines see them,
// which keeps float32 arguments small wherever the ray has travelled.
vec3 fold(vec3 p) {
    return u_period > 0.0 ? p - u_period * floor(p / u_period + 0.5) : p;
}
float field_at(vec3 p) { return field(fold(p)); }
vec3 gradient_at(vec3 p) { return gradient(fold(p)); }

// First positive root of v + b x + a x^2 with v > 0 (NO_LIMIT when there is none), written so
// that it does not cancel.
float first_root(float v, float b, float a) {
    float disc = b * b - 4.0 * a * v;
    if (a > 0.0 && (b >= 0.0 || disc < 0.0)) return NO_LIMIT;
    float denominator = sqrt(max(disc, 0.0)) - b;
    return denominator > 0.0 ? 2.0 * v / denominator : NO_LIMIT;
}

// Convexity of ||x||_p along every ray: outside the surface the tangent line is a lower bound,
// so Newton's step is safe, and a ray moving away from the solid can never come back. Inside,
// Hoelder's inequality bounds the slope by ||d||_p.
float lame_step(vec3 rd, Sample here) {
    float g = here.value;
    float slope = dot(here.grad, rd);
    if (g > 0.0) return slope < 0.0 ? g / -slope : NO_LIMIT;
    vec3 ad = abs(rd);
    float norm_d = u_power_inf ? max(ad.x, max(ad.y, ad.z))
                               : pow(dot(pow(max(ad, vec3(1e-30)), vec3(u_power)), vec3(1.0)), 1.0 / u_power);
    return -g / norm_d;
}

// The step of the highest order the tracer allows, from g and its slope along the ray, a
// first-order step, the exact second derivative and its bound, the exact third derivative and
// its bound, and the bound on the fourth.
float ordered_step(float g, float grad_along, float directional, float curvature, float curvature_bound,
                   float jerk, float jerk_bound, float snap_bound) {
    if (u_tracer == TRACER_DIRECTIONAL) return directional;
    // Work with v = +-g > 0, and the derivatives with the same sign, so the bounds keep v > 0.
    float side = g >= 0.0 ? 1.0 : -1.0;
    float v = abs(g);
    float slope = side * grad_along;
    float taylor = first_root(v, slope, -0.5 * curvature_bound);
    float step_size = max(directional, taylor);
    if (u_tracer == TRACER_TAYLOR) return step_size;
    // On [0, D] the higher terms are at least D x^2 times a constant, so the first root of that
    // quadratic, capped at D, is a safe step. Try a few D.
    float half_curvature = 0.5 * side * curvature;
    float reach_d = taylor;
    for (int i = 0; i < 5; ++i) {
        float higher = u_tracer == TRACER_CUBIC ? -jerk_bound * reach_d / 6.0
                                                : min(0.0, side * jerk / 6.0 - snap_bound * reach_d / 24.0) * reach_d;
        step_size = max(step_size, min(first_root(v, slope, half_curvature + higher), reach_d));
        reach_d *= 2.0;
    }
    return step_size;
}

// The cosine family, g = scale (sum cos(k x_i) - rhs). With a_n = sum |d_i|^n:
//   |g'| <= scale k a_1,  g'' = -scale k^2 sum d_i^2 cos(k x_i),  g''' = scale k^3 sum d_i^3 sin(k x_i),
//   |g'''| <= scale k^3 a_3,  |g''''| <= scale k^4 a_4.
// The sines are those of the gradient, the cosines those of the field: the higher orders cost
// arithmetic, not evaluations.
float cosine_step(vec3 p, vec3 rd, Sample here) {
    float g = here.value;
    vec3 grad = here.grad;
    vec3 ad = abs(rd);
    float a1 = ad.x + ad.y + ad.z;
    vec3 d2 = rd * rd;
    float directional, curvature, curvature_bound, jerk, jerk_bound, snap_bound;
    if (u_surface == SURFACE_SCHWARZ) {
        directional = abs(g) / a1;
        curvature = -dot(d2, here.cosines);
        curvature_bound = 1.0;
        jerk = dot(d2 * rd, -grad);               // sin p = -grad
        jerk_bound = dot(d2, ad);
        snap_bound = dot(d2, d2);
    } else {  // triple cos, scale 2 / k^2; the local bound |sin(k x)| / k <= |x| covers s -> 0
        float k = triple_cos_k();
        float reach = dot(ad, abs(p));
        float local_step = sqrt(reach * reach + abs(g)) - reach;
        directional = max(local_step, k > 0.0 ? abs(g) * k / (2.0 * a1) : 0.0);
        curvature = -2.0 * dot(d2, here.cosines);
        curvature_bound = 2.0;
        jerk = -k * k * dot(d2 * rd, grad);       // 2 k sum d^3 sin(kx), with sin(kx) = -(k/2) grad
        jerk_bound = 2.0 * k * dot(d2, ad);
        snap_bound = 2.0 * k * k * dot(d2, d2);
    }
    return ordered_step(g, dot(grad, rd), directional, curvature, curvature_bound, jerk, jerk_bound, snap_bound);
}

#ifdef NODAL_SURFACE
// A trigonometric polynomial (docs/math.md §5): g'' and g''' along the ray are exact (from the
// sample), and |g^(n)| <= M_n = sum a_k |w_k . d|^n for every n. Inside a sheet the drawn field
// T - |f - c| has a crease at f = c that no smooth bound sees, so there only the first-order
// step is taken.
float nodal_step(vec3 rd, Sample here) {
    vec4 m = g_nodal_bounds;
    float directional = abs(here.value) / max(m.x, 1e-30);
    if (drawn_as_sheet() && here.value > 0.0) return directional;
    return ordered_step(here.value, dot(here.grad, rd), directional, here.cosines.x, m.y, here.cosines.y, m.z, m.w);
}
#endif

// p is already folded into the period cell; here is the field there (with derivatives unless
// the tracer is Hart's, which needs none).
float safe_step(vec3 p, vec3 rd, Sample here) {
    float global_step = hart_step(p, here.value);
    if (u_tracer == TRACER_HART) return global_step;
    if (u_surface == SURFACE_SCHWARZ || u_surface == SURFACE_TRIPLE_COS) return max(global_step, cosine_step(p, rd, here));
    if (u_surface == SURFACE_LAME) return max(global_step, lame_step(rd, here));
#ifdef NODAL_SURFACE
    if (u_surface == SURFACE_NODAL) return max(global_step, nodal_step(rd, here));
#endif
    return global_step;
}

Sample sample_for_tracer(vec3 q) {
    // No ?: between structures: WebGL refuses it, though GLSL ES 3.00 allows it.
    if (u_tracer == TRACER_HART) return Sample(field(q), vec3(0.0), vec3(0.0));
    return sample_field(q);
}

struct Hit {
    bool  found;
    float t;       // distance along the unit ray
    float side;    // sign of the drawn field on the eye's side of the hit (seen_side: of f - c)
    int   evals;   // evaluations of the field
};

// The side of the surface a hit at p is seen from: the sign of f - c on the eye's side of it,
// +1 or -1, given `drawn`, the sign there of the drawn field. A bare surface draws f - c itself
// and a solid +-(f - c), so the sign follows from `drawn`. A sheet's T - |f - c| says nothing of
// the sign of f - c, which is that of the face hit: +1 on the face bounding f > c + T, -1 on the
// face bounding f < c - T, from outside the sheet or inside it. It is read at p itself, where
// |f - c| = T, as far from changing sign as any point on the ray (evals does not count it).
float seen_side(vec3 p, float drawn) {
#ifdef NODAL_SURFACE
    if (u_surface == SURFACE_NODAL) {
        if (drawn_as_sheet()) return nodal_field(fold(p)) - u_level >= 0.0 ? 1.0 : -1.0;
        return u_solid_sign < 0.0 ? -drawn : drawn;
    }
#endif
    return drawn;
}

// Newton's step only places a hit well where the field is smooth; edges and vertices (the
// octahedron, the cube, polyhedra) get a few bisections first.
bool field_is_smooth() {
    if (u_surface == SURFACE_SCHWARZ || u_surface == SURFACE_TRIPLE_COS) return true;
    return u_surface == SURFACE_LAME && !u_power_inf && u_power > 1.0;
}

// The first crossing lies in (a, b]: no crossing before a (the safe step said so), and g(b) has
// the other sign; t0 < a is where the last step started. A smooth field is placed by the cubic
// that matches g and g' at t0 and b (Hermite), solved by Newton's method inside [a, b], with no
// further evaluation of f. Only the bracket is a bound (the hit is off by at most b - a, the
// tolerance); the cubic's error is fourth order in the last step's length b - t0, which nothing
// makes small (docs/math.md §2.2). Fields with kinks are bisected first.
float refine(vec3 ro, vec3 rd, float t0, Sample at_t0, float a, float b, Sample at_b, inout int evals) {
    float gb = at_b.value;
    int bisections = u_refine_steps + (field_is_smooth() ? 0 : 6);
    if (bisections > 0) {
        for (int i = 0; i < bisections; ++i) {
            float m = 0.5 * (a + b);
            float gm = field_at(ro + m * rd);
            ++evals;
            if (gm * gb < 0.0) a = m; else { b = m; gb = gm; }
        }
        float slope = dot(gradient_at(ro + b * rd), rd);
        return slope != 0.0 ? clamp(b - gb / slope, a, b) : b;
    }
    bool have = u_tracer != TRACER_HART;  // Hart's tracer sampled no gradients on the way
    float s0 = dot(have ? at_t0.grad : gradient_at(ro + t0 * rd), rd);
    float sb = dot(have ? at_b.grad : gradient_at(ro + b * rd), rd);
    float g0 = at_t0.value;
    float h = b - t0;
    float lo = (a - t0) / h;
    float u = sb != 0.0 ? clamp(1.0 - gb / (sb * h), lo, 1.0) : 1.0;
    for (int i = 0; i < 4; ++i) {
        float u2 = u * u, u3 = u2 * u;
        float p = (2.0 * u3 - 3.0 * u2 + 1.0) * g0 + (u3 - 2.0 * u2 + u) * h * s0
                + (-2.0 * u3 + 3.0 * u2) * gb + (u3 - u2) * h * sb;
        float dp = (6.0 * u2 - 6.0 * u) * g0 + (3.0 * u2 - 4.0 * u + 1.0) * h * s0
                 + (-6.0 * u2 + 6.0 * u) * gb + (3.0 * u2 - 2.0 * u) * h * sb;
        if (dp == 0.0) break;
        u = clamp(u - p / dp, lo, 1.0);
    }
    return t0 + u * h;
}

// Distance from q (folded) to the drawn surface, estimated to first order as |g| / |grad g|,
// and pushed out by how far the nearest surface point (one Newton step away) lies outside the
// clip box: that part is not drawn, so it may not shadow. Continuous, so penumbrae have no
// hard edge at the box. `p` is q before folding (the box lives in world space).
float drawn_distance(vec3 p, float g, vec3 grad) {
    float grad2 = dot(grad, grad);
    float d = abs(g) / max(sqrt(grad2), 1e-6);
    if (u_bounds < 0.0) return d;
    vec3 foot = p - grad * (g / max(grad2, 1e-12));
    return d + length(max(abs(foot - u_box_center) - u_box_half, vec3(0.0)));
}

// The smallest ratio drawn distance / t over the segment [t0, t1] of a ray, from the Hermite
// cubic of g through both ends (values and slopes known): arithmetic only, no evaluations, and
// continuous from one pixel to the next, so a penumbra has no steps, teeth or bands.
float segment_clearance(vec3 ro, vec3 rd, float t0, Sample a, float t1, Sample b) {
    float h = t1 - t0;
    float s0 = dot(a.grad, rd) * h, s1 = dot(b.grad, rd) * h;
    float ga = length(a.grad), gb = length(b.grad);
    float best = NO_LIMIT;
    for (int i = 1; i <= 4; ++i) {
        float u = float(i) * 0.25;
        float u2 = u * u, u3 = u2 * u;
        float g = (2.0 * u3 - 3.0 * u2 + 1.0) * a.value + (u3 - 2.0 * u2 + u) * s0
                + (-2.0 * u3 + 3.0 * u2) * b.value + (u3 - u2) * s1;
        vec3 grad = mix(a.grad, b.grad, u) * (mix(ga, gb, u) / max(length(mix(a.grad, b.grad, u)), 1e-6));
        float t = t0 + u * h;
        best = min(best, drawn_distance(ro + t * rd, g, grad) / max(t, 1e-6));
    }
    return best;
}

// Sphere tracing from t_start to t_end. With `track`, `clearance` is the smallest ratio of the
// distance to drawn geometry over t along the way (the angle by which the ray misses it), for
// soft shadows; camera rays pass track = false and the compiler drops that arithmetic.
Hit trace_tracked(vec3 ro, vec3 rd, float t_start, float t_end, bool track, inout float clearance) {
    Hit hit = Hit(false, t_end, 0.0, 0);
    if (t_start >= t_end) return hit;
    g_ray_dir = rd;
#ifdef NODAL_SURFACE
    g_nodal_bounds = nodal_bounds(rd);
#endif
    float t = t_start;
    Sample here = sample_for_tracer(fold(ro + t * rd));
    hit.evals = 1;
    hit.side = here.value >= 0.0 ? 1.0 : -1.0;
    if (here.value == 0.0 || u_tracer == TRACER_FLOOR) { hit.found = true; hit.t = t; return hit; }
    while (hit.evals < u_max_steps) {
        float safe = safe_step(fold(ro + t * rd), rd, here);
        float tolerance = u_tolerance * max(t, 1e-3);
        float reach = t + safe;  // no crossing in [t, reach]
        float t_next = min(reach + tolerance, t_end);
        Sample next = sample_for_tracer(fold(ro + t_next * rd));
        ++hit.evals;
        if (next.value * hit.side <= 0.0) {
            hit.found = true;
            hit.t = refine(ro, rd, t, here, min(reach, t_next), t_next, next, hit.evals);
            return hit;
        }
        if (track) clearance = min(clearance, segment_clearance(ro, rd, t, here, t_next, next));
        if (t_next >= t_end) return hit;
        t = t_next;
        here = next;
    }
    return hit;
}

Hit trace(vec3 ro, vec3 rd, float t_start, float t_end) {
    float unused = NO_LIMIT;
    return trace_tracked(ro, rd, t_start, t_end, false, unused);
}
