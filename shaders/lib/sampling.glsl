// Random numbers and the directions a path tracer draws from them (docs/math.md §8): a counter-
// based stream hashed from (seed, pixel, sample, dimension), so the same seed gives the same bits
// on every run and in any order of the GPU's work; a deterministic pixel pattern for the camera
// rays; cosine-weighted, GGX and cone directions; the material a path bounces off.
#include "common.glsl"

// -- random numbers -----------------------------------------------------------------------------
// An integer hash with good avalanche (Wellons' lowbias32).
uint rng_mix(uint x) {
    x ^= x >> 16; x *= 0x7feb352du;
    x ^= x >> 15; x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

uint g_rng_key = 0u;    // the sample's stream: a hash of seed, pixel and sample index
uint g_rng_count = 0u;  // the next dimension of that stream

void rng_start(uvec2 pixel, uint index, uint seed) {
    g_rng_key = rng_mix(seed ^ rng_mix(pixel.x ^ rng_mix(pixel.y ^ rng_mix(index + 0x632be5abu))));
    g_rng_count = 0u;
}

// The stream's next number, uniform on [0, 1) in steps of 2^-24 (exact in float32).
float rng_next() {
    uint x = rng_mix(rng_mix(g_rng_key + g_rng_count * 0x9e3779b9u));
    g_rng_count += 1u;
    return float(x >> 8) * (1.0 / 16777216.0);
}

vec2 rng_next2() {
    float a = rng_next();
    return vec2(a, rng_next());
}

// Where sample `index` looks through its pixel, in pixels from the centre: Roberts' R2 sequence
// (x_i = frac(1/2 + i (1/g, 1/g^2)), g the plastic number) in 32-bit fixed point, so sample 0 is
// the pixel's centre (the raster's ray) and every prefix of the sequence covers the pixel evenly.
vec2 pixel_jitter(int index) {
    uint i = uint(index);
    uvec2 x = uvec2(i * 0xc13fa9a9u, i * 0x91e10da6u) + uvec2(0x80000000u);
    return vec2(x >> 8) * (1.0 / 16777216.0) - 0.5;
}

// -- directions ---------------------------------------------------------------------------------
// An orthonormal frame (t1, t2, n) around the unit vector n (Duff et al. 2017).
mat3 frame_around(vec3 n) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    return mat3(vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x), vec3(b, s + n.y * n.y * a, -n.y), n);
}

// Cosine-weighted directions around frame[2] (Malley's method): density cos(theta) / pi.
vec3 cosine_direction(mat3 frame, vec2 u) {
    float r = sqrt(u.x);
    float phi = TAU * u.y;
    return normalize(frame * vec3(r * cos(phi), r * sin(phi), sqrt(max(1.0 - u.x, 0.0))));
}

// Uniform directions in the cone of cos(angle) >= cos_max around the unit vector axis.
vec3 cone_direction(vec3 axis, float cos_max, vec2 u) {
    float c = 1.0 - u.x * (1.0 - cos_max);
    float s = sqrt(max(1.0 - c * c, 0.0));
    float phi = TAU * u.y;
    return normalize(frame_around(axis) * vec3(s * cos(phi), s * sin(phi), c));
}

// GGX (Trowbridge-Reitz) with roughness alpha: the normal distribution D(h) (density of
// microfacet normals times cos(theta_h)), the Smith masking of one direction, and a microfacet
// normal drawn with density D(h) cos(theta_h).
float ggx_d(float cos_h, float alpha) {
    float a2 = alpha * alpha;
    float k = cos_h * cos_h * (a2 - 1.0) + 1.0;
    return a2 / (PI * k * k);
}

float ggx_g1(float cos_v, float alpha) {
    float a2 = alpha * alpha;
    return 2.0 * cos_v / (cos_v + sqrt(a2 + (1.0 - a2) * cos_v * cos_v));
}

vec3 ggx_half(mat3 frame, float alpha, vec2 u) {
    float cos_h = sqrt((1.0 - u.x) / (1.0 + (alpha * alpha - 1.0) * u.x));
    float sin_h = sqrt(max(1.0 - cos_h * cos_h, 0.0));
    float phi = TAU * u.y;
    return normalize(frame * vec3(sin_h * cos(phi), sin_h * sin(phi), cos_h));
}

// Schlick's Fresnel reflectance for reflectance f0 at normal incidence.
float schlick(float f0, float cos_theta) {
    float m = clamp(1.0 - cos_theta, 0.0, 1.0);
    float m2 = m * m;
    return f0 + (1.0 - f0) * m2 * m2 * m;
}

// -- the material -------------------------------------------------------------------------------
// A Lambertian base of albedo `base` under a glossy dielectric layer: reflectance f0 at normal
// incidence (0: no layer, a purely Lambertian surface) and GGX roughness alpha. n faces wo.
//   f(wo, wi) = F(wo.h) D(h) G1(wo) G1(wi) / (4 cos_o cos_i) + (1 - F(cos_o)) base / pi
struct Material {
    vec3  base;
    float f0;
    float alpha;
};

// The layer's share of the light reflected towards wo: the probability of sampling its lobe.
float layer_weight(Material m, float cos_o) {
    return m.f0 > 0.0 ? schlick(m.f0, cos_o) : 0.0;
}

vec3 material_f(Material m, vec3 n, vec3 wo, vec3 wi) {
    float cos_o = max(dot(n, wo), 1e-6), cos_i = dot(n, wi);
    if (cos_i <= 0.0) return vec3(0.0);
    vec3 diffuse = (1.0 - layer_weight(m, cos_o)) * m.base / PI;
    if (m.f0 <= 0.0) return diffuse;
    vec3 h = normalize(wo + wi);
    float gloss = schlick(m.f0, max(dot(wo, h), 0.0)) * ggx_d(max(dot(n, h), 0.0), m.alpha)
                * ggx_g1(cos_o, m.alpha) * ggx_g1(cos_i, m.alpha) / (4.0 * cos_o * cos_i);
    return diffuse + vec3(gloss);
}

// Draws the next direction wi from wo: the layer's lobe with probability F(cos_o), the cosine
// lobe otherwise, and weight = f cos_i / pdf with the pdf of both lobes together (one-sample
// MIS), so a path's throughput is multiplied by it. False when wi lies below the surface (the
// path ends). A Lambertian surface's weight is its albedo exactly.
bool sample_material(Material m, vec3 n, vec3 wo, float u_lobe, vec2 u, out vec3 wi, out vec3 weight) {
    mat3 frame = frame_around(n);
    float cos_o = max(dot(n, wo), 1e-6);
    float p_layer = layer_weight(m, cos_o);
    wi = u_lobe < p_layer ? reflect(-wo, ggx_half(frame, m.alpha, u)) : cosine_direction(frame, u);
    weight = vec3(0.0);
    float cos_i = dot(n, wi);
    if (cos_i <= 0.0) return false;
    if (p_layer <= 0.0) {
        weight = m.base;
        return true;
    }
    vec3 h = normalize(wo + wi);
    float cos_h = max(dot(n, h), 0.0);
    float pdf_layer = ggx_d(cos_h, m.alpha) * cos_h / (4.0 * max(dot(wo, h), 1e-6));
    float pdf = p_layer * pdf_layer + (1.0 - p_layer) * cos_i / PI;
    weight = material_f(m, n, wo, wi) * cos_i / max(pdf, 1e-12);
    return true;
}
