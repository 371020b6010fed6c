// The {4,6} tiling of the sham Schwarz surface, read straight off a hit point through the
// surface's symmetry (docs/math.md §3): no mesh, no tables. Works on the scaled coordinates
// k x, so the whole triple cos family shares it.
#include "surfaces.glsl"

// The TEXTURE_* ids are injected from raymarch/model/scene.py (raymarch.gl.ids).

#ifdef TEXTURE_FIXED
const bool u_texture_on = TEXTURE_FIXED != 0;
#else
uniform bool      u_texture_on;
#endif
uniform sampler2D u_texture;
uniform float     u_texture_size;   // texels along a side
uniform vec3      u_lattice_offset; // periods the host moved the eye by (keeps square ids stable)

struct TilePoint {
    vec2  uv;        // in the square's tile: centre S at (1/2, 1/2), vertices C at the corners
    float square;    // a stable id of the square
    int   klass;     // its colour class
};

float tiling_scale() {
    return u_surface == SURFACE_TRIPLE_COS ? triple_cos_k() : 1.0;
}

void swap_slots(inout float a, inout float b) { float t = a; a = b; b = t; }

TilePoint tile_point(vec3 p) {
    vec3 q = p * tiling_scale();
    // 1. translate into [-pi, pi]^3; 2. mirrors x = 0, y = 0, z = 0; 3. sort x >= y >= z.
    vec3 local_cell = floor(q / TAU + 0.5);
    vec3 t = q - TAU * local_cell;
    vec3 cell = local_cell + u_lattice_offset;
    vec3 a = abs(t);
    vec3 s = vec3(t.x < 0.0 ? -1.0 : 1.0, t.y < 0.0 ? -1.0 : 1.0, t.z < 0.0 ? -1.0 : 1.0);
    int reflections = int(t.x < 0.0) + int(t.y < 0.0) + int(t.z < 0.0);
    vec3 axis = vec3(0.0, 1.0, 2.0);
    if (a.x < a.y) { swap_slots(a.x, a.y); swap_slots(s.x, s.y); swap_slots(cell.x, cell.y); swap_slots(axis.x, axis.y); ++reflections; }
    if (a.y < a.z) { swap_slots(a.y, a.z); swap_slots(s.y, s.z); swap_slots(cell.y, cell.z); swap_slots(axis.y, axis.z); ++reflections; }
    if (a.x < a.y) { swap_slots(a.x, a.y); swap_slots(s.x, s.y); swap_slots(cell.x, cell.y); swap_slots(axis.x, axis.y); ++reflections; }
    // The quarter square S = (pi, pi/2, 0), M1 = (2pi/3, 2pi/3, 0), M2 = (pi, pi/3, pi/3),
    // C = (pi/2, pi/2, pi/2): alpha, beta are 0 on its sides through S and 1 on those through C.
    float alpha = clamp((PI - a.x) / max(PI - a.y, 1e-6), 0.0, 1.0);
    float beta = clamp(a.z / max(a.y, 1e-6), 0.0, 1.0);
    // The quarters of one square meet on the mirrors x = pi and z = 0 through S; the signs say
    // which quarter this is, which makes (A, B) a chart of the whole square.
    vec2 chart = vec2(alpha * s.x, beta * s.z);
    int flips = reflections + int(s.x < 0.0) + int(s.z < 0.0);
    if (u_texture_mode == TEXTURE_CHIRAL && flips % 2 == 1) chart = chart.yx;  // keep handedness
    // The square's centre in units of pi/2 on the unfolded lattice, slot by slot.
    vec3 centre_slots = vec3(2.0 * s.x + 4.0 * cell.x, s.y + 4.0 * cell.y, 4.0 * cell.z);
    vec3 centre;
    centre[int(axis.x)] = centre_slots.x;
    centre[int(axis.y)] = centre_slots.y;
    centre[int(axis.z)] = centre_slots.z;
    TilePoint tp;
    tp.uv = 0.5 + 0.5 * chart;
    tp.square = dot(centre, vec3(1.0, 257.0, 66049.0));
    // Three colours follow the square's plane (the axis it faces), like Escher's colour
    // symmetry; other counts hash the square's centre.
    if (u_colors == 3) {
        tp.klass = int(axis.y);
    } else {
        uvec3 h = uvec3(ivec3(centre) + 4096);
        uint mixed = (h.x * 73856093u) ^ (h.y * 19349663u) ^ (h.z * 83492791u);
        tp.klass = u_colors > 0 ? int(mixed % uint(u_colors)) : 0;
    }
    return tp;
}

// Where (u, v) reads the image, and how much the read stretches texels (for the mip level).
vec2 texture_coordinates(vec2 uv, out float stretch) {
    stretch = 1.0;
    if (u_texture_kind == TEXTURE_TILE) return uv;
    // The tile is the Klein picture of one square (vertices at radius sqrt(2/3)); the disk
    // image is the Poincare picture, reached by k -> k / (1 + sqrt(1 - |k|^2)).
    vec2 klein = (2.0 * uv - 1.0) / sqrt(3.0);
    float root = sqrt(max(1.0 - dot(klein, klein), 1e-6));
    vec2 poincare = klein / (1.0 + root);
    stretch = 1.0 / (sqrt(3.0) * (1.0 + root));
    return 0.5 + 0.5 * poincare;
}

// Rotate the hue of a linear colour (in YIQ), by the square's class.
vec3 recolor(vec3 c, int klass) {
    if (u_colors <= 0) return c;
    float angle = 6.28318530717959 * float(klass) / float(u_colors);
    mat3 to_yiq = mat3(0.299, 0.596, 0.211, 0.587, -0.274, -0.523, 0.114, -0.322, 0.312);
    mat3 from_yiq = mat3(1.0, 1.0, 1.0, 0.956, -0.272, -1.106, 0.621, -0.647, 1.703);
    vec3 yiq = to_yiq * c;
    float cs = cos(angle), sn = sin(angle);
    yiq.yz = mat2(cs, sn, -sn, cs) * yiq.yz;
    return max(from_yiq * yiq, vec3(0.0));
}

// The pattern's colour at p and its coverage (alpha). footprint: the pixel's width on the
// surface in world units, which sets the mip level; screen derivatives of the folded
// coordinates would jump at every mirror line and draw bright seams there.
vec4 pattern(vec3 p, float footprint) {
    TilePoint tp = tile_point(p);
    float stretch;
    vec2 st = texture_coordinates(tp.uv, stretch);
    float texels = footprint * tiling_scale() / PI * u_texture_size * stretch;
    vec4 texel = textureLod(u_texture, st, log2(max(texels, 1e-6)));
    return vec4(recolor(texel.rgb, tp.klass), texel.a);
}
