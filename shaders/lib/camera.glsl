// The pinhole camera and the clip box: how a pixel becomes a ray, and which part of the ray
// may meet drawn geometry. Every entry shader that traces rays shares these.

uniform vec2  u_resolution;    // full image size in pixels
uniform vec3  u_eye;
uniform vec3  u_forward;
uniform vec3  u_right;
uniform vec3  u_up;
uniform float u_tan_half_fov;
uniform float u_bounds;        // the clip box's largest half-size; negative for none
uniform vec3  u_box_center;    // the clip box's centre and half-sizes (any axis-aligned box)
uniform vec3  u_box_half;

// Pixel coordinates (x right, y up from the bottom edge) to a unit ray direction.
vec3 ray_direction(vec2 pixel) {
    vec2 ndc = 2.0 * pixel / u_resolution - 1.0;
    vec2 film = ndc * u_tan_half_fov * vec2(u_resolution.x / u_resolution.y, 1.0);
    return normalize(u_forward + film.x * u_right + film.y * u_up);
}

// Ray against the box [-b, b] (b per axis) around the origin: the parameter interval inside it,
// empty when x > y.
vec2 box_interval(vec3 ro, vec3 rd, vec3 b) {
    vec3 inv = 1.0 / rd;
    vec3 t0 = (-b - ro) * inv;
    vec3 t1 = (b - ro) * inv;
    vec3 lo = min(t0, t1), hi = max(t0, t1);
    return vec2(max(max(lo.x, lo.y), lo.z), min(min(hi.x, hi.y), hi.z));
}

// The part of the ray ro + t rd, 0 <= t <= t_far, inside the clip box (empty when x >= y).
// The box is convex, so a ray that leaves it never comes back.
vec2 clip_span(vec3 ro, vec3 rd, float t_far) {
    if (u_bounds < 0.0) return vec2(0.0, t_far);
    vec2 box = box_interval(ro - u_box_center, rd, u_box_half);
    return vec2(max(box.x, 0.0), min(box.y, t_far));
}

// The outward normal of the clip box's face at a point p on it (the axis of the largest
// |p_i - centre_i| / half_i).
vec3 box_normal(vec3 world) {
    vec3 p = (world - u_box_center) / u_box_half;
    vec3 a = abs(p);
    if (a.x >= max(a.y, a.z)) return vec3(sign(p.x), 0.0, 0.0);
    if (a.y >= a.z) return vec3(0.0, sign(p.y), 0.0);
    return vec3(0.0, 0.0, sign(p.z));
}
