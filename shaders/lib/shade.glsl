// Shading: two colours for the two sides of the surface, a soft key light, hemispheric ambient
// and a background gradient. Everything here is in linear light; sRGB encoding comes last.

uniform vec3  u_color_positive;  // side where f > 0 (linear RGB)
uniform vec3  u_color_negative;  // side where f < 0
uniform vec3  u_sky_top;
uniform vec3  u_sky_bottom;
uniform vec3  u_light_dir;       // towards the key light, world space, unit
uniform float u_fog;             // extinction per unit distance; 0 for none

vec3 background(vec3 rd, vec3 up) {
    float h = 0.5 + 0.5 * dot(rd, up);
    return mix(u_sky_bottom, u_sky_top, smoothstep(0.0, 1.0, h));
}

vec3 shade(vec3 rd, vec3 n, float side, vec3 up) {
    // Light the side that faces the eye; the stored normal keeps the field's orientation.
    vec3 nf = dot(n, rd) > 0.0 ? -n : n;
    vec3 base = side > 0.0 ? u_color_positive : u_color_negative;
    // Wrapped diffuse reads as a broad, soft key light rather than a point.
    float wrap = 0.35;
    float diffuse = max((dot(nf, u_light_dir) + wrap) / (1.0 + wrap), 0.0);
    vec3 ambient = mix(u_sky_bottom, u_sky_top, 0.5 + 0.5 * dot(nf, up)) * 0.55;
    vec3 halfway = normalize(u_light_dir - rd);
    float specular = pow(max(dot(nf, halfway), 0.0), 40.0) * 0.18;
    float rim = pow(1.0 - max(dot(nf, -rd), 0.0), 4.0) * 0.12;
    return base * (0.85 * diffuse + ambient) + vec3(specular + rim);
}

vec3 apply_fog(vec3 color, vec3 sky, float t) {
    return mix(sky, color, exp(-u_fog * t));
}

vec3 linear_to_srgb(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}
