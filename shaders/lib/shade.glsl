// Shading: two colours for the two sides of the surface, a soft key light, hemispheric ambient
// and a background gradient. Everything here is in linear light; sRGB encoding comes last.
#include "camera.glsl"
#include "trace.glsl"

uniform vec3  u_color_positive;  // side where f > 0 (linear RGB)
uniform vec3  u_color_negative;  // side where f < 0
uniform vec3  u_sky_top;
uniform vec3  u_sky_bottom;
uniform vec3  u_light_dir;       // towards the key light, world space, unit
uniform float u_fog;             // extinction per unit distance; 0 for none
uniform int   u_shadow_steps;    // 0 turns soft shadows off

// First-order distance to the surface, |f| / |grad f|. Shading only needs an estimate, and
// this one, unlike the tracer's safe bound, does not shrink where the gradient is weak (which
// drew contour bands into the shadows).
// Only the surface inside the clip box is drawn, so only it may occlude: counts is false when
// the nearest surface point (one Newton step away) lies outside the box.
float distance_estimate(vec3 p, out bool counts) {
    vec3 q = fold(p);
    float g = field(q);
    vec3 grad = gradient(q);
    vec3 foot = p - grad * (g / max(dot(grad, grad), 1e-12));
    counts = u_bounds < 0.0 || all(lessThanEqual(abs(foot), vec3(u_bounds)));
    return min(abs(g) / max(length(grad), 1e-6), hart_step(q, g) * 4.0);
}

// Ambient occlusion from a few distance probes along the normal (Quilez's five-tap estimate).
float occlusion(vec3 p, vec3 n, float scale) {
    float occluded = 0.0, weight = 1.0;
    for (int i = 1; i <= 5; ++i) {
        float h = scale * 0.06 * float(i);
        bool counts;
        float d = distance_estimate(p + n * h, counts);
        occluded += counts ? weight * max(h - d, 0.0) : 0.0;
        weight *= 0.6;
    }
    return clamp(1.0 - 2.2 * occluded / scale, 0.0, 1.0);
}

// Penumbra from the closest approach of a ray towards the light (Quilez's soft shadow, with
// the closest approach estimated between consecutive probes, which removes banding).
float soft_shadow(vec3 p, vec3 l, float t_max, float softness, float scale) {
    float lit = 1.0, t = 0.0, previous = 1e10;
    for (int i = 0; i < u_shadow_steps && t < t_max; ++i) {
        bool counts;
        float d = distance_estimate(p + l * t, counts);
        float y = d * d / (2.0 * previous);
        float closest = sqrt(max(d * d - y * y, 0.0));
        if (counts) lit = min(lit, softness * closest / max(t - y, 1e-4));
        if (lit < 0.005) return 0.0;
        previous = d;
        t += clamp(d, 0.01 * scale, 0.2 * scale);
    }
    return smoothstep(0.0, 1.0, clamp(lit, 0.0, 1.0));
}

vec3 background(vec3 rd, vec3 up) {
    float h = 0.5 + 0.5 * dot(rd, up);
    return mix(u_sky_bottom, u_sky_top, smoothstep(0.0, 1.0, h));
}

// scale: the size of the scene's features, which sets the reach of occlusion and shadows;
// shadow_reach: how far towards the light the surface is drawn (the clip box ends shadows too).
vec3 shade(vec3 p, vec3 rd, vec3 n, vec3 base, vec3 up, float scale, float shadow_reach) {
    // Light the side that faces the eye; the stored normal keeps the field's orientation.
    vec3 nf = dot(n, rd) > 0.0 ? -n : n;
    vec3 lift = p + nf * (1e-3 * scale);
    float ao = occlusion(lift, nf, scale);
    // Wrapped diffuse reads as a broad, soft key light rather than a point.
    float wrap = 0.25;
    float diffuse = max((dot(nf, u_light_dir) + wrap) / (1.0 + wrap), 0.0);
    if (u_shadow_steps > 0 && diffuse > 0.0)
        diffuse *= mix(0.25, 1.0, soft_shadow(lift + nf * 0.02 * scale, u_light_dir, min(4.0 * scale, shadow_reach), 8.0, scale));
    vec3 ambient = mix(u_sky_bottom, u_sky_top, 0.5 + 0.5 * dot(nf, up)) * 0.6 * ao;
    vec3 halfway = normalize(u_light_dir - rd);
    float specular = pow(max(dot(nf, halfway), 0.0), 48.0) * 0.25 * diffuse;
    float rim = pow(1.0 - max(dot(nf, -rd), 0.0), 4.0) * 0.10 * ao;
    return base * (0.9 * diffuse * mix(0.6, 1.0, ao) + ambient) + vec3(specular + rim);
}

vec3 apply_fog(vec3 color, vec3 sky, float t) {
    return mix(sky, color, exp(-u_fog * t));
}
