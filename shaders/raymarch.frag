// Sphere-traces one implicit surface per pixel. Depending on u_output the pixel is a shaded
// colour (sRGB, or linear for supersampling), or raw data for the AOVs (depth, steps, side,
// normal, tile coordinates).

// The OUTPUT_* ids are injected from raymarch/gl/ids.py: COLOR (sRGB), DEPTH writes (depth,
// evaluations, side, hit), NORMAL (normal, hit), UV (u, v, square id, hit), LINEAR linear
// colour for supersampling on the host, LIGHT (key light visibility, ambient occlusion, 0, hit).

#include "lib/camera.glsl"
#include "lib/trace.glsl"
#include "lib/shade.glsl"
#include "lib/tiling.glsl"

uniform vec2  u_pixel_offset;  // where this viewport sits in the full image (tiles)
#ifdef OUTPUT_FIXED
const int u_output = OUTPUT_FIXED;
#else
uniform int   u_output;
#endif
uniform vec2  u_subpixel;     // where in the pixel this pass samples, in pixels from its centre
uniform float u_feature_scale; // size of the surface's features (a quarter period, or r)
uniform float u_pixel_angle;   // a pixel's width per unit distance, for texture filtering

out vec4 frag;

Hit cast_ray(vec3 rd) {
    vec2 span = clip_span(u_eye, rd, u_far);
    if (span.x >= span.y) return Hit(false, u_far, 0.0, 0);
    return trace(u_eye, rd, span.x, span.y);
}

// Linear colour and coverage (0 where the ray meets nothing, for transparent backgrounds).
vec4 radiance(vec3 rd) {
    vec3 sky = background(rd, u_up);
    Hit hit = cast_ray(rd);
    if (!hit.found) return vec4(sky, 0.0);
    vec3 p = u_eye + hit.t * rd;
    vec3 n = normalize(gradient_at(p));
    vec3 base = hit.side > 0.0 ? u_color_positive : u_color_negative;
    if (u_texture_on) {
        float footprint = hit.t * u_pixel_angle / max(abs(dot(n, rd)), 0.2);
        vec4 tile = pattern(p, footprint);
        base = mix(base, tile.rgb, tile.a);
    }
    Light light = light_at(p, rd, n, u_feature_scale, u_far);
    return vec4(apply_fog(shade(rd, n, base, u_up, light), sky, hit.t), 1.0);
}

void main() {
    vec2 pixel = gl_FragCoord.xy + u_pixel_offset;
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
        Light light = light_at(p, rd, normalize(gradient_at(p)), u_feature_scale, u_far);
        frag = vec4(light.visibility, light.ambient, 0.0, 1.0);
    } else if (u_output == OUTPUT_UV) {
        TilePoint tp = tile_point(u_eye + hit.t * rd);
        frag = hit.found ? vec4(tp.uv, tp.square, 1.0) : vec4(0.0);
    } else {
        vec3 n = hit.found ? normalize(gradient_at(u_eye + hit.t * rd)) : vec3(0.0);
        frag = vec4(n, found);
    }
}
