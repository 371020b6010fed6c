// Path-traced stills (docs/math.md §8): one path per pixel per pass, added to the sum of the
// passes before (u_accum), in linear light. Every segment of a path, camera ray, bounce and
// shadow ray alike, is traced with lib/trace.glsl's safe tracer over its span in the clip box,
// so every bounce meets the exact surface. Sample 0 of a pixel is the raster's camera ray
// through the pixel's centre; OUTPUT_DEPTH writes that ray's hit as raymarch.frag does.
//
// Output: OUTPUT_LINEAR adds (radiance, coverage) to u_accum; OUTPUT_DEPTH writes (depth,
// evaluations, side, hit) of the ray through each pixel's centre.

#include "lib/camera.glsl"
#include "lib/trace.glsl"
#include "lib/shade.glsl"
#include "lib/tiling.glsl"
#include "lib/sampling.glsl"

uniform vec2  u_pixel_offset;  // where this viewport sits in the full image (tiles)
uniform bool  u_caps;          // solids and sheets: the clip box's faces close them
uniform vec2  u_color_range;   // the scalar's value at the colormap's two ends
uniform float u_feature_scale; // size of the surface's features (a quarter period, or r)
uniform float u_pixel_angle;   // a pixel's width per unit distance, for texture filtering
#ifdef OUTPUT_FIXED
const int u_output = OUTPUT_FIXED;
#else
uniform int   u_output;
#endif

uniform uint      u_seed;          // the picture's seed
uniform int       u_sample;        // this pass's sample index in every pixel
uniform bool      u_accumulate;    // add u_accum (false on a tile's first pass)
uniform sampler2D u_accum;         // the sum of this tile's earlier passes
uniform bool      u_transparent;   // no background: a miss adds nothing (coverage 0)
uniform int       u_max_bounces;   // a path ends after this many surface points
uniform float     u_key_light;     // the key light's irradiance at normal incidence; 0: off
uniform float     u_key_cos;       // cos of the key light's angular radius
uniform float     u_specular;      // the glossy layer's reflectance at normal incidence
uniform float     u_roughness;     // its GGX alpha

const float CAP_SIDE = 2.0;
// Bounces before Russian roulette may end a path, and the largest survival probability.
const int ROULETTE_AFTER = 3;
const float ROULETTE_MAX = 0.95;

out vec4 frag;

// raymarch.frag's camera ray, unchanged: the first hit of sample 0 is the raster's.
Hit cast_ray(vec3 rd) {
    vec2 span = clip_span(u_eye, rd, u_far);
    if (span.x >= span.y) return Hit(false, u_far, 0.0, 0);
    if (u_caps && span.x > 0.0 && field_at(u_eye + span.x * rd) > 0.0) return Hit(true, span.x, CAP_SIDE, 1);
    Hit hit = trace(u_eye, rd, span.x, span.y);
    if (hit.found) hit.side = seen_side(u_eye + hit.t * rd, hit.side);
    return hit;
}

// The same for a ray from any point (a bounce leaves from a surface point, lifted off it).
Hit cast_from(vec3 ro, vec3 rd) {
    vec2 span = clip_span(ro, rd, u_far);
    if (span.x >= span.y) return Hit(false, u_far, 0.0, 0);
    if (u_caps && span.x > 0.0 && field_at(ro + span.x * rd) > 0.0) return Hit(true, span.x, CAP_SIDE, 1);
    Hit hit = trace(ro, rd, span.x, span.y);
    if (hit.found) hit.side = seen_side(ro + hit.t * rd, hit.side);
    return hit;
}

vec3 hit_normal(vec3 p, Hit hit) {
    return hit.side == CAP_SIDE ? box_normal(p) : normalize(gradient_at(p));
}

vec2 curvatures_at(vec3 p) {
    vec3 q = fold(p);
    return curvatures(gradient(q), hessian(q));
}

// The scalar that --color-by names, as raymarch.frag reads it.
float scalar_at(vec3 p) {
    if (u_color_by == COLOR_BY_MEAN_CURVATURE) return curvatures_at(p).x;
    if (u_color_by == COLOR_BY_GAUSSIAN_CURVATURE) return curvatures_at(p).y;
#ifdef TRUE_DISTANCE
    if (u_color_by == COLOR_BY_TRUE_DISTANCE) {
        vec3 q = fold(p);
        return truemin_field(q) / max(length(truemin_gradient(q)), 1e-6);
    }
#endif
    vec3 world = p + u_lattice_offset * u_period;
    return u_color_by == COLOR_BY_X ? world.x : (u_color_by == COLOR_BY_Y ? world.y : world.z);
}

// The albedo at a hit: the raster's base colour (side, cap, colormap, pattern). `travelled` is
// the path's length so far, which sets the pattern's filter width.
vec3 albedo_at(vec3 p, vec3 n, vec3 rd, Hit hit, float travelled) {
    vec3 base = hit.side == CAP_SIDE ? u_cap_color : (hit.side > 0.0 ? u_color_positive : u_color_negative);
    if (u_color_by != COLOR_BY_SIDE && hit.side != CAP_SIDE)
        base = colormap((scalar_at(p) - u_color_range.x) / (u_color_range.y - u_color_range.x));
    if (u_texture_on) {
        float footprint = travelled * u_pixel_angle / max(abs(dot(n, rd)), 0.2);
        vec4 tile = pattern(p, footprint);
        base = mix(base, tile.rgb, tile.a);
    }
    return base;
}

// Next-event estimation of the key light from `lift` (a surface point lifted towards nf): one
// direction in the light's cone, its shadow ray traced with the camera rays' tracer inside the
// clip box. Estimates the integral of f L cos over the cone, L = u_key_light / (its solid angle).
vec3 key_light(Material m, vec3 lift, vec3 nf, vec3 wo) {
    vec3 l = cone_direction(u_light_dir, u_key_cos, rng_next2());
    float cos_l = dot(nf, l);
    if (cos_l <= 0.0) return vec3(0.0);
    if (u_shadows) {
        vec2 span = clip_span(lift, l, u_far);
        if (span.x < span.y && trace(lift, l, span.x, span.y).found) return vec3(0.0);
    }
    return material_f(m, nf, wo, l) * (cos_l * u_key_light);
}

// One path through the pixel: (radiance, coverage of its camera ray).
vec4 path(vec2 pixel) {
    vec3 rd = ray_direction(pixel + pixel_jitter(u_sample));
    Hit hit = cast_ray(rd);
    if (!hit.found) return vec4(u_transparent ? vec3(0.0) : background(rd, u_up), 0.0);
    vec3 ro = u_eye;
    vec3 radiance = vec3(0.0), throughput = vec3(1.0);
    float travelled = 0.0;
    for (int bounce = 0; bounce < u_max_bounces; ++bounce) {
        vec3 p = ro + hit.t * rd;
        // The air as the raster draws it, on every segment: the sky's light in, the rest out.
        float kept = air_transmittance(hit.t);
        radiance += throughput * (1.0 - kept) * background(rd, u_up);
        throughput *= kept;
        travelled += hit.t;
        vec3 n = hit_normal(p, hit);
        vec3 nf = dot(n, rd) > 0.0 ? -n : n;
        vec3 wo = -rd;
        Material m = Material(albedo_at(p, n, rd, hit, travelled), u_specular, u_roughness);
        vec3 lift = lift_off(p, nf, u_feature_scale);
        if (u_key_light > 0.0) radiance += throughput * key_light(m, lift, nf, wo);
        vec3 wi, weight;
        float u_lobe = rng_next();
        if (!sample_material(m, nf, wo, u_lobe, rng_next2(), wi, weight)) break;
        throughput *= weight;
        if (bounce >= ROULETTE_AFTER - 1) {  // Russian roulette: unbiased, ends dim paths early
            float survive = min(max(throughput.r, max(throughput.g, throughput.b)), ROULETTE_MAX);
            if (rng_next() >= survive) break;
            throughput /= survive;
        }
        ro = lift;
        rd = wi;
        hit = cast_from(ro, rd);
        if (!hit.found) {
            radiance += throughput * background(rd, u_up);
            break;
        }
    }
    return vec4(radiance, 1.0);
}

void main() {
    vec2 pixel = gl_FragCoord.xy + u_pixel_offset;
    if (u_output == OUTPUT_DEPTH) {
        Hit hit = cast_ray(ray_direction(pixel));
        frag = vec4(hit.t, float(hit.evals), hit.side, hit.found ? 1.0 : 0.0);
        return;
    }
    rng_start(uvec2(ivec2(floor(pixel))), uint(u_sample), u_seed);
    vec4 sample_value = path(pixel);
    // A sample that is not a number would spoil every later pass of its pixel.
    if (any(isnan(sample_value)) || any(isinf(sample_value))) sample_value = vec4(0.0, 0.0, 0.0, sample_value.a);
    frag = sample_value + (u_accumulate ? texelFetch(u_accum, ivec2(gl_FragCoord.xy), 0) : vec4(0.0));
}
