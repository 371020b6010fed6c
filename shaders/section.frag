// Cross sections of the 3D surfaces by a plane, two ways:
//  - MODE_PLANE: the plane seen face on. Its two sides (f > 0, f < 0) are tinted, the section
//    curve f = 0 is an anti-aliased line of constant pixel width (f / |grad f| with the gradient
//    projected onto the plane), and a plane curve of lib/curves.glsl (the matching oblique
//    squircle of the paper) can be drawn over it.
//  - MODE_CUT: the surface sphere-traced in the half-space dot(n, p) <= d, inside the clip box,
//    with the plane drawn as a translucent sheet carrying the same two curves.
// MODE_DATA writes (f, |grad f| in the plane, distance in pixels, 1) for the plane view.

// The MODE_* ids are injected from raymarch/gl/ids.py.

#include "lib/camera.glsl"
#include "lib/trace.glsl"
#include "lib/shade.glsl"
#include "lib/curves.glsl"

uniform int   u_mode;
uniform int   u_ssaa;
// The plane: p = origin + x u + y v, unit normal n = u x v, offset d = dot(n, origin).
uniform vec3  u_plane_origin;
uniform vec3  u_plane_u;
uniform vec3  u_plane_v;
uniform vec3  u_plane_normal;
uniform float u_section_curvature; // bound on the field's second derivative (0: first order)
// Plane view: the world point (x, y) at the panel centre and the size of a pixel.
uniform vec2  u_center;
uniform float u_pixel;
uniform float u_feature_scale;
// Drawing.
uniform vec3  u_section_color;
uniform float u_section_width;
uniform bool  u_match;           // draw the matching plane curve
uniform int   u_match_kind;
uniform vec4  u_match_params;
uniform vec3  u_match_color;
uniform float u_match_width;
uniform vec3  u_fill_positive;
uniform vec3  u_fill_negative;
uniform float u_sheet_alpha;     // cut view: opacity of the plane's tint
uniform vec3  u_grid_color;
uniform vec3  u_axis_color;
uniform float u_grid_spacing;
uniform bool  u_axes;

out vec4 frag;

// Field at a point of the plane with in-plane coordinates xy: (f, df/dx, df/dy).
vec3 section_field(vec2 xy) {
    vec3 p = fold(u_plane_origin + xy.x * u_plane_u + xy.y * u_plane_v);
    vec3 g = gradient(p);
    return vec3(field(p), dot(g, u_plane_u), dot(g, u_plane_v));
}

float section_distance(vec3 fg) {
    float v = abs(fg.x);
    float g = length(fg.yz);
    return 2.0 * v / max(g + sqrt(g * g + 2.0 * u_section_curvature * v), 1e-30);
}

// The two curves over a colour, for a point xy of the plane seen at `pixel` world units a pixel.
vec3 draw_curves(vec3 color, vec2 xy, vec3 fg, float pixel) {
    color = mix(color, u_section_color, line_coverage(section_distance(fg) / pixel, u_section_width));
    if (u_match) {
        vec3 m = curve_field(u_match_kind, u_match_params, xy);
        float d = curve_distance(m, curve_hessian(u_match_kind, u_match_params, xy)) / pixel;
        color = mix(color, u_match_color, line_coverage(d, u_match_width));
    }
    return color;
}

vec3 plane_color(vec2 pixel) {
    vec2 xy = u_center + (pixel - 0.5 * u_resolution) * u_pixel;
    vec3 fg = section_field(xy);
    vec3 color = fg.x >= 0.0 ? u_fill_positive : u_fill_negative;
    color = mix(color, u_grid_color, grid_coverage(xy, u_grid_spacing, u_pixel, 1.0));
    if (u_axes) color = mix(color, u_axis_color, axes_coverage(xy, u_pixel, 1.2));
    return draw_curves(color, xy, fg, u_pixel);
}

vec3 cut_color(vec2 pixel) {
    vec3 rd = ray_direction(pixel);
    vec3 sky = background(rd, u_up);
    vec2 box = clip_span(u_eye, rd, u_far);
    if (box.x >= box.y) return sky;
    float offset = dot(u_plane_normal, u_plane_origin);
    float above = dot(u_plane_normal, u_eye) - offset;   // > 0: the eye is on the removed side
    float dn = dot(u_plane_normal, rd);
    vec2 span = box;
    float t_plane = -1.0;
    if (dn != 0.0) {
        t_plane = -above / dn;
        if (dn > 0.0) span.y = min(span.y, t_plane); else span.x = max(span.x, t_plane);
    } else if (above > 0.0) {
        return sky;
    }
    float slack = 1e-4 * max(t_plane, 1.0);  // a plane on a face of the box still shows
    bool sheet = t_plane >= box.x - slack && t_plane <= box.y + slack && t_plane > 0.0;
    vec3 color = sky;
    float t_hit = 1e30;
    if (span.x < span.y) {
        Hit hit = trace(u_eye, rd, span.x, span.y);
        if (hit.found) {
            t_hit = hit.t;
            vec3 p = u_eye + hit.t * rd;
            vec3 n = normalize(gradient(fold(p)));
            // What lies beyond the plane is cut away, so it casts no shadow either.
            float reach = u_far;
            float towards = dot(u_plane_normal, u_light_dir);
            if (towards > 0.0) reach = max((offset - dot(u_plane_normal, p)) / towards, 0.0);
            vec3 base = seen_side(p, hit.side) > 0.0 ? u_color_positive : u_color_negative;
            g_cut = vec4(u_plane_normal, offset);  // nor does it occlude
            color = shade(rd, n, base, u_up, light_at(p, rd, n, u_feature_scale, reach));
        }
    }
    if (sheet && t_plane <= t_hit) {
        vec3 q = u_eye + t_plane * rd;
        vec2 xy = vec2(dot(q - u_plane_origin, u_plane_u), dot(q - u_plane_origin, u_plane_v));
        vec3 fg = section_field(xy);
        color = mix(color, fg.x >= 0.0 ? u_color_positive : u_color_negative, u_sheet_alpha);
        // World size of a pixel on the sheet, across the line of sight.
        float pixel_size = t_plane * 2.0 * u_tan_half_fov / u_resolution.y;
        color = draw_curves(color, xy, fg, pixel_size);
    }
    return color;
}

void main() {
    if (u_mode == MODE_DATA) {
        vec2 xy = u_center + (gl_FragCoord.xy - 0.5 * u_resolution) * u_pixel;
        vec3 fg = section_field(xy);
        frag = vec4(fg.x, length(fg.yz), section_distance(fg) / u_pixel, 1.0);
        return;
    }
    vec3 sum = vec3(0.0);
    g_ao_pixel = gl_FragCoord.xy;
    g_ao_passes = u_ssaa * u_ssaa;  // the samples share the pixel's occlusion directions
    for (int a = 0; a < u_ssaa; ++a)
        for (int b = 0; b < u_ssaa; ++b) {
            g_ao_pass = a * u_ssaa + b;
            vec2 pixel = gl_FragCoord.xy + (vec2(a, b) + 0.5) / float(u_ssaa) - 0.5;
            sum += u_mode == MODE_CUT ? cut_color(pixel) : plane_color(pixel);
        }
    frag = vec4(linear_to_srgb(sum / float(u_ssaa * u_ssaa)), 1.0);
}
