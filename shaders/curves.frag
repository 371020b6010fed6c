// Plane curves (Lame, oblique squircle) drawn as anti-aliased lines of constant pixel width,
// several overlaid in their own colours, over a grid and axes. Blending is in linear light.

#include "lib/curves.glsl"

// CURVES_OUTPUT_DATA writes (F, |grad F|, distance in pixels, coverage) of curve u_probe.

uniform vec2  u_resolution;      // panel size in pixels
uniform vec2  u_center;          // world point at the panel's centre
uniform float u_pixel;           // world units per pixel
uniform int   u_count;
uniform int   u_kind[MAX_CURVES];
uniform vec4  u_params[MAX_CURVES];   // (p or s, r, h, clip): clip > 0 restricts to |x|, |y| <= clip
uniform vec3  u_color[MAX_CURVES];    // linear RGB
uniform float u_outside_alpha;   // opacity of a curve outside its clip square
uniform float u_line_width;      // pixels
uniform vec3  u_background;      // linear RGB
uniform vec3  u_grid_color;
uniform vec3  u_axis_color;
uniform float u_grid_spacing;    // world units; 0 for no grid
uniform bool  u_axes;
uniform int   u_ssaa;
uniform int   u_output;
uniform int   u_probe;

out vec4 frag;

vec3 pixel_color(vec2 pixel) {
    vec2 q = u_center + (pixel - 0.5 * u_resolution) * u_pixel;
    vec3 color = u_background;
    color = mix(color, u_grid_color, grid_coverage(q, u_grid_spacing, u_pixel, 1.0));
    if (u_axes) color = mix(color, u_axis_color, axes_coverage(q, u_pixel, 1.2));
    for (int i = 0; i < MAX_CURVES; ++i) {
        if (i >= u_count) break;
        vec3 fg = curve_field(u_kind[i], u_params[i], q);
        float distance = curve_distance(fg, curve_hessian(u_kind[i], u_params[i], q)) / u_pixel;
        float alpha = line_coverage(distance, u_line_width);
        float clip = u_params[i].w;
        if (clip > 0.0) {
            float inside = clamp((clip - max(abs(q.x), abs(q.y))) / u_pixel + 0.5, 0.0, 1.0);
            alpha *= mix(u_outside_alpha, 1.0, inside);
        }
        color = mix(color, u_color[i], alpha);
    }
    return color;
}

void main() {
    if (u_output == CURVES_OUTPUT_DATA) {
        vec2 q = u_center + (gl_FragCoord.xy - 0.5 * u_resolution) * u_pixel;
        vec3 fg = curve_field(u_kind[u_probe], u_params[u_probe], q);
        float distance = curve_distance(fg, curve_hessian(u_kind[u_probe], u_params[u_probe], q)) / u_pixel;
        frag = vec4(fg.x, length(fg.yz), distance, line_coverage(distance, u_line_width));
        return;
    }
    vec3 sum = vec3(0.0);
    for (int a = 0; a < u_ssaa; ++a)
        for (int b = 0; b < u_ssaa; ++b)
            sum += pixel_color(gl_FragCoord.xy + (vec2(a, b) + 0.5) / float(u_ssaa) - 0.5);
    frag = vec4(linear_to_srgb(sum / float(u_ssaa * u_ssaa)), 1.0);
}
