// Sphere-traces one implicit surface per pixel. Depending on u_output the pixel is a shaded
// colour (sRGB, or linear for supersampling), or raw data for the AOVs (depth, steps, side,
// normal, tile coordinates).

// The OUTPUT_* ids are injected from raymarch/gl/ids.py: COLOR (sRGB), DEPTH writes (depth,
// evaluations, side, hit), NORMAL (normal, hit), UV (u, v, square id, hit), LINEAR linear
// colour for supersampling on the host, LIGHT (key light visibility, ambient occlusion, 0, hit), CURVATURE (mean, Gaussian, 0, hit).

#include "lib/camera.glsl"
#include "lib/trace.glsl"
#include "lib/shade.glsl"
#include "lib/tiling.glsl"

uniform vec2  u_pixel_offset;  // where this viewport sits in the full image (tiles)
uniform bool  u_caps;          // solids and sheets: the clip box's faces close them
uniform vec2  u_color_range;   // the scalar's value at the colormap's two ends

// The side AOV's value for a cap (the sides of the surface, the sign of f - c, are +1 and -1).
const float CAP_SIDE = 2.0;
#ifdef OUTPUT_FIXED
const int u_output = OUTPUT_FIXED;
#else
uniform int   u_output;
#endif
uniform vec2  u_subpixel;     // where in the pixel this pass samples, in pixels from its centre
uniform float u_feature_scale; // size of the surface's features (a quarter period, or r)
uniform float u_pixel_angle;   // a pixel's width per unit distance, for texture filtering
uniform int   u_ao_pass;       // this pass among the picture's u_ao_passes (supersamples): its share of
uniform int   u_ao_passes;     // each pixel's occlusion directions

// The ground: the plane z = -b (1 + GROUND_GAP) under the clip box [-b, b]^3, of albedo
// GROUND_ALBEDO (linear), faded into the sky from 2 to GROUND_FADE box half-sizes off the z axis.
const float GROUND_GAP = 0.03;
const float GROUND_FADE = 6.0;
const vec3  GROUND_ALBEDO = vec3(0.55);

out vec4 frag;

Hit cast_ray(vec3 rd) {
    vec2 span = clip_span(u_eye, rd, u_far);
    if (span.x >= span.y) return Hit(false, u_far, 0.0, 0);
    // A ray that enters the box inside the solid meets the cap there.
    if (u_caps && span.x > 0.0 && field_at(u_eye + span.x * rd) > 0.0) return Hit(true, span.x, CAP_SIDE, 1);
    Hit hit = trace(u_eye, rd, span.x, span.y);
    if (hit.found) hit.side = seen_side(u_eye + hit.t * rd, hit.side);  // of f - c, for the colours and the AOV
    return hit;
}

// The unit normal at a hit: the field's, or the box face's on a cap.
vec3 hit_normal(vec3 p, Hit hit) {
    return hit.side == CAP_SIDE ? box_normal(p) : normalize(gradient_at(p));
}

// Mean and Gaussian curvature of the drawn surface at p.
vec2 curvatures_at(vec3 p) {
    vec3 q = fold(p);
    return curvatures(gradient(q), hessian(q));
}

// The scalar that --color-by names, at a surface point.
float scalar_at(vec3 p) {
    if (u_color_by == COLOR_BY_MEAN_CURVATURE) return curvatures_at(p).x;
    if (u_color_by == COLOR_BY_GAUSSIAN_CURVATURE) return curvatures_at(p).y;
#ifdef TRUE_DISTANCE
    if (u_color_by == COLOR_BY_TRUE_DISTANCE) {  // signed distance to the true minimal surface
        vec3 q = fold(p);
        return truemin_field(q) / max(length(truemin_gradient(q)), 1e-6);
    }
#endif
    vec3 world = p + u_lattice_offset * u_period;
    return u_color_by == COLOR_BY_X ? world.x : (u_color_by == COLOR_BY_Y ? world.y : world.z);
}

// Where a ray that meets no drawn geometry meets the ground, or -1: the eye above it, before u_far.
float ground_t(vec3 rd) {
    if (!u_ground || u_bounds < 0.0 || rd.z >= 0.0) return -1.0;
    float t = (u_box_center.z - u_box_half.z * (1.0 + GROUND_GAP) - u_eye.z) / rd.z;
    return t > 0.0 && t < u_far ? t : -1.0;
}

// The ground's colour and coverage at distance t along rd: lit by the key light, shadowed by
// the drawn geometry (the shadow march from the plane towards the light), and darkened near it
// by ambient occlusion (the same directions as a surface point's, so its contact shadow).
vec4 ground_radiance(vec3 rd, float t, vec3 sky) {
    vec3 p = u_eye + t * rd;
    vec3 up = vec3(0.0, 0.0, 1.0);
    Light light = light_at(p, rd, up, u_feature_scale, u_far);
    light.sky = 0.0;  // no rim on a plane: its grazing far part fades into the sky instead
    vec3 c = seen_through_air(shade(rd, up, GROUND_ALBEDO, u_up, light), sky, t);
    float cover = 1.0 - smoothstep(2.0, GROUND_FADE, length(p.xy - u_box_center.xy) / u_bounds);
    return vec4(mix(sky, c, cover), cover);
}

// Linear colour and coverage (0 where the ray meets nothing, for transparent backgrounds).
vec4 radiance(vec3 rd) {
    vec3 sky = background(rd, u_up);
    Hit hit = cast_ray(rd);
    if (!hit.found) {
        float t = ground_t(rd);
        return t > 0.0 ? ground_radiance(rd, t, sky) : vec4(sky, 0.0);
    }
    vec3 p = u_eye + hit.t * rd;
    vec3 n = hit_normal(p, hit);
    vec3 base = hit.side == CAP_SIDE ? u_cap_color : (hit.side > 0.0 ? u_color_positive : u_color_negative);
    if (u_color_by != COLOR_BY_SIDE && hit.side != CAP_SIDE)
        base = colormap((scalar_at(p) - u_color_range.x) / (u_color_range.y - u_color_range.x));
    if (u_texture_on) {
        float footprint = hit.t * u_pixel_angle / max(abs(dot(n, rd)), 0.2);
        vec4 tile = pattern(p, footprint);
        base = mix(base, tile.rgb, tile.a);
    }
    Light light = light_at(p, rd, n, u_feature_scale, u_far);
    return vec4(seen_through_air(shade(rd, n, base, u_up, light), sky, hit.t), 1.0);
}

void main() {
    vec2 pixel = gl_FragCoord.xy + u_pixel_offset;
    g_ao_pixel = pixel;
    g_ao_pass = u_ao_pass;
    g_ao_passes = u_ao_passes;
    // One sample per pixel: supersampling is passes at sub-pixel offsets averaged by the host in
    // linear light, because llvmpipe runs a trace nested in a sample loop about 2.5 times slower.
    if (u_output == OUTPUT_COLOR || u_output == OUTPUT_LINEAR) {
        vec4 c = radiance(ray_direction(pixel + u_subpixel));
        frag = vec4(u_output == OUTPUT_COLOR ? linear_to_srgb(c.rgb) : c.rgb, c.a);
        return;
    }
    vec3 rd = ray_direction(pixel);
    Hit hit = cast_ray(rd);
    float found = hit.found ? 1.0 : 0.0;
    if (u_output == OUTPUT_DEPTH) {
        frag = vec4(hit.t, float(hit.evals), hit.side, found);
    } else if (u_output == OUTPUT_LIGHT) {
        if (!hit.found) { frag = vec4(0.0); return; }
        vec3 p = u_eye + hit.t * rd;
        Light light = light_at(p, rd, hit_normal(p, hit), u_feature_scale, u_far);
        frag = vec4(light.visibility, light.ambient, 0.0, 1.0);
    } else if (u_output == OUTPUT_CURVATURE) {
        frag = hit.found && hit.side != CAP_SIDE ? vec4(curvatures_at(u_eye + hit.t * rd), 0.0, 1.0) : vec4(0.0);
    } else if (u_output == OUTPUT_UV) {
        TilePoint tp = tile_point(u_eye + hit.t * rd);
        frag = hit.found ? vec4(tp.uv, tp.square, 1.0) : vec4(0.0);
    } else {
        vec3 n = hit.found ? hit_normal(u_eye + hit.t * rd, hit) : vec3(0.0);
        frag = vec4(n, found);
    }
}
