// Sphere tracing with a pluggable step rule. A step rule returns a distance along the ray over
// which the field cannot change sign; the tracer never steps less than the hit tolerance, so a
// crossing narrower than that tolerance is the only kind it may miss.
#include "surfaces.glsl"
// Tracer ids are kept in step with raymarch/uniforms.py.
#define TRACER_HART 0

uniform int   u_tracer;
uniform int   u_max_steps;     // cap on evaluations of the field per ray
uniform int   u_refine_steps;  // bisection steps once a crossing is bracketed
uniform float u_tolerance;     // hit tolerance, relative to the distance from the eye
uniform float u_far;           // rays end here

float safe_step(vec3 p, vec3 rd, float g) {
    return hart_step(p, g);
}

struct Hit {
    bool  found;
    float t;       // distance along the unit ray
    float side;    // sign of the field on the eye's side of the hit
    int   evals;   // evaluations of the field
};

// Ray against the box [-b, b]^3: the parameter interval inside it, empty when x > y.
vec2 box_interval(vec3 ro, vec3 rd, float b) {
    vec3 inv = 1.0 / rd;
    vec3 t0 = (-vec3(b) - ro) * inv;
    vec3 t1 = (vec3(b) - ro) * inv;
    vec3 lo = min(t0, t1), hi = max(t0, t1);
    return vec2(max(max(lo.x, lo.y), lo.z), min(min(hi.x, hi.y), hi.z));
}

// The crossing lies in (a, b]; bisect, then place it by linear interpolation of the bracket.
float refine(vec3 ro, vec3 rd, float a, float ga, float b, float gb, inout int evals) {
    for (int i = 0; i < u_refine_steps; ++i) {
        float m = 0.5 * (a + b);
        float gm = field(ro + m * rd);
        ++evals;
        if (gm * ga > 0.0) { a = m; ga = gm; } else { b = m; gb = gm; }
    }
    float w = ga / (ga - gb);
    return a + (b - a) * clamp(w, 0.0, 1.0);
}

Hit trace(vec3 ro, vec3 rd, float t_start, float t_end) {
    Hit hit = Hit(false, t_end, 0.0, 0);
    if (t_start >= t_end) return hit;
    float t = t_start;
    float g = field(ro + t * rd);
    hit.evals = 1;
    hit.side = g >= 0.0 ? 1.0 : -1.0;
    if (g == 0.0) { hit.found = true; hit.t = t; return hit; }
    while (hit.evals < u_max_steps) {
        vec3 p = ro + t * rd;
        float dt = max(safe_step(p, rd, g), u_tolerance * max(t, 1e-3));
        float t_next = min(t + dt, t_end);
        float g_next = field(ro + t_next * rd);
        ++hit.evals;
        if (g_next * hit.side <= 0.0) {
            hit.found = true;
            hit.t = refine(ro, rd, t, g, t_next, g_next, hit.evals);
            return hit;
        }
        if (t_next >= t_end) return hit;
        t = t_next;
        g = g_next;
    }
    return hit;
}
