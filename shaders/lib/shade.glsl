// Shading: two colours for the two sides of the surface, a light rig (key, fill, rim and a
// hemisphere ambient), the background gradient and the air between the eye and what it sees.
// Everything here is in linear light; sRGB encoding comes last.
#include "camera.glsl"
#include "trace.glsl"

uniform vec3  u_light_dir;       // towards the key light, world space, unit
uniform float u_ao_radius;       // reach of ambient occlusion: geometry farther off occludes nothing
// Directions of the occlusion estimate: many for stills, none while the view moves. Moving frames
// fix it at 0 (AO_SAMPLES_FIXED): llvmpipe runs a loop's body once even when no pixel enters it.
#ifdef AO_SAMPLES_FIXED
const int     u_ao_samples = AO_SAMPLES_FIXED;
#else
uniform int   u_ao_samples;
#endif

// Radians of clearance that a shadow ray needs to see the full light: the penumbra's width.
const float SHADOW_SOFTNESS = 8.0;
// 1 - cos(view angle) past which the rim light (its fourth power) is traced for occlusion.
const float RIM_GRAZING = 0.3;

// The light rig (docs/guide.md, "Light"), in units of the base colour's reflectance. The key is
// u_light_dir, wrapped (a broad source) and shadowed; the fill and the rim are derived from the
// key and the camera, so they turn with the view and cost no uniform and no shadow ray.
const float KEY_WEIGHT = 0.90;
const float KEY_WRAP = 0.10;
const float FILL_WEIGHT = 0.12;
// The rim: a back light seen along silhouettes, (1 - cos view angle)^4 times its Lambert term,
// plus a faint sheen all round (the sky's reflection at grazing angles).
const float RIM_WEIGHT = 0.6;
const float RIM_SHEEN = 0.06;
// The hemisphere ambient: light from the sky above (the camera's up) and bounced off the
// ground below, mixed by the normal's height.
const vec3  SKY_LIGHT = vec3(0.32, 0.34, 0.38);
const vec3  GROUND_LIGHT = vec3(0.07, 0.065, 0.06);

// Ambient occlusion (docs/math.md §6): the fraction of the cosine-weighted hemisphere around the
// normal n that is open, no drawn geometry within u_ao_radius. Each of u_ao_samples directions is
// marched with the camera rays' safe steps over its part inside the clip box (and before a cut,
// g_cut); a crossing there is a drawn surface point, and the direction is closed.

// Drawn geometry beyond a cut plane (where dot(xyz, p) > w) occludes nothing; xyz = 0: no cut.
vec4 g_cut = vec4(0.0);
// Which share of its pixel's directions a sample takes: the entry shader sets the pixel (whose
// hash shifts the pattern) and the sample's pass among the pixel's passes (supersamples).
vec2 g_ao_pixel = vec2(0.0);
int  g_ao_pass = 0;
int  g_ao_passes = 1;

// Most evaluations of the field one occlusion ray takes; the last looks at its end.
const int AO_MAX_EVALS = 24;

// An integer hash with good avalanche (Wellons' lowbias32).
uint hash32(uint x) {
    x ^= x >> 16; x *= 0x7feb352du;
    x ^= x >> 15; x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

// Whether the ray ro + t rd, 0 < t <= t_end, meets drawn geometry: a sign change of the drawn
// field after a safe step (no refinement: only whether, not where, matters). A ray about to run
// out of steps (crawling along a wall) jumps to its end: closed if the field's sign there differs.
// `here` is the field at ro, where the ray starts (t = 0).
bool meets_drawn(vec3 ro, vec3 rd, float t_end, Sample here) {
    float t = 0.0;
    float side = here.value >= 0.0 ? 1.0 : -1.0;
    for (int i = 1; i < AO_MAX_EVALS; ++i) {
        float reach = t + safe_step(fold(ro + t * rd), rd, here);
        float t_next = i == AO_MAX_EVALS - 1 ? t_end : min(reach + u_tolerance * max(t, 1e-3), t_end);
        Sample next = sample_for_tracer(fold(ro + t_next * rd));
        if (next.value * side <= 0.0) return true;
        if (t_next >= t_end) return false;
        t = t_next;
        here = next;
    }
    return false;
}

// The open fraction from p (already lifted off the surface) around the unit normal n facing the
// eye. A pixel's directions are one Fibonacci lattice of M = N x passes points on the unit square,
// ((j + 1/2) / M, j / golden), mapped to the cosine-weighted hemisphere by Malley's method, so ao
// is the plain mean of the directions' visibility; pass i of the pixel's passes takes the points
// j = i, i + passes, ..., so supersampling averages one stratified set. The lattice is shifted
// (Cranley-Patterson) by the pixel's place in a 4 x 4 ordered dither plus a hash of the pixel, so
// neighbouring pixels do not share a pattern and a 4 x 4 block's shifts are stratified too.
float occlusion(vec3 p, vec3 n) {
    int count = u_ao_samples;
    int passes = max(g_ao_passes, 1);
    float total = float(count * passes);
    uvec2 bits = uvec2(ivec2(floor(g_ao_pixel)) + 65536);
    uint h = hash32(bits.x ^ hash32(bits.y + 0x9e3779b9u));
    uint x = bits.x ^ bits.y, y = bits.y;
    float bayer = float(((x & 1u) << 3) | ((y & 1u) << 2) | ((x & 2u)) | ((y >> 1) & 1u));
    vec2 shift = vec2((bayer + float(h >> 8) / 16777216.0) / 16.0, float(hash32(h) >> 8) / 16777216.0);
    // An orthonormal frame around n (Duff et al. 2017).
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    vec3 t1 = vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    vec3 t2 = vec3(b, s + n.y * n.y * a, -n.y);
#ifndef NODAL_SURFACE
    // The field at p is the same for every direction (a nodal sample holds derivatives along its
    // ray); sampled only where there are directions.
    Sample start = Sample(0.0, vec3(0.0), vec3(0.0));
    for (int i = 0; i < min(count, 1); ++i) start = sample_for_tracer(fold(p));
#endif
    float open = 0.0;
    for (int k = 0; k < count; ++k) {
        float j = float(g_ao_pass + k * passes);
        float u1 = fract((j + 0.5) / total + shift.x);
        float phi = TAU * fract(j * 0.6180339887498949 + shift.y);
        float r = sqrt(u1);
        vec3 w = normalize(r * cos(phi) * t1 + r * sin(phi) * t2 + sqrt(max(1.0 - u1, 0.0)) * n);
        vec2 span = clip_span(p, w, u_ao_radius);
        float towards_cut = dot(g_cut.xyz, w);
        if (towards_cut > 0.0) span.y = min(span.y, max((g_cut.w - dot(g_cut.xyz, p)) / towards_cut, 0.0));
        if (span.x >= span.y) { open += 1.0; continue; }
        vec3 ro = p + span.x * w;
        g_ray_dir = w;
#ifdef NODAL_SURFACE
        g_nodal_bounds = nodal_bounds(w);
        Sample here = sample_for_tracer(fold(ro));
#else
        Sample here = start;  // ro is p: p lies in the box (span.x is 0 up to rounding)
#endif
        if (!meets_drawn(ro, w, span.y - span.x, here)) open += 1.0;
    }
    return count > 0 ? open / float(count) : 1.0;  // no directions: nothing occludes
}

// Visibility of the key light from p, in [0, 1]. The ray towards the light is traced with the
// camera's safe steps over the part of it inside the clip box (and before t_max): a crossing
// there is a drawn surface point, and the light is blocked (0). Otherwise the penumbra comes
// from the angle by which the ray clears drawn geometry: `softness` / radian to full light.
float light_visibility(vec3 p, vec3 l, float t_max, float softness) {
    vec2 span = clip_span(p, l, t_max);
    if (span.x >= span.y) return 1.0;
    float clearance = NO_LIMIT;
    Hit hit = trace_tracked(p, l, span.x, span.y, true, clearance);
    if (hit.found) return 0.0;
    return smoothstep(0.0, 1.0, clamp(softness * clearance, 0.0, 1.0));
}

// Where shading starts a ray from a hit: lifted off the surface along the normal that faces the
// eye, so the ray does not find the hit itself again.
vec3 lift_off(vec3 p, vec3 nf, float scale) {
    return p + nf * (2e-3 * scale);
}

struct Light {
    float visibility;  // the key light's: the factor its direct light is multiplied by
    float ambient;     // ambient occlusion: the factor of the ambient light
    float sky;         // whether the rim's light reaches the point (1) or drawn geometry blocks it (0)
};

// scale: the size of the scene's features, which sets the lift off the surface; shadow_reach:
// how far towards the light geometry is drawn (the clip box, or a cut, ends shadows too).
Light light_at(vec3 p, vec3 rd, vec3 n, float scale, float shadow_reach) {
    vec3 nf = dot(n, rd) > 0.0 ? -n : n;
    vec3 lift = lift_off(p, nf, scale);
    Light light = Light(1.0, occlusion(lift, nf), 1.0);
    // The rim (a back light along silhouettes, and the sky's sheen) arrives at grazing angles
    // from behind the surface, from about where the view ray's reflection goes: where that
    // reflection meets drawn geometry (a tunnel's far wall behind a silhouette) the rim's light
    // is blocked, and drawing it would be light leaking in. Only grazing pixels, where the rim
    // is more than 1% of its strength, trace it; whether, not how closely, it clears geometry
    // counts (a convex silhouette's reflection leaves tangent to the surface). This one ray is
    // the rim's occlusion: the fill and the rim trace no shadow rays of their own.
    if (1.0 - max(dot(nf, -rd), 0.0) > RIM_GRAZING) {
        vec3 r = reflect(rd, nf);
        vec2 span = clip_span(lift, r, shadow_reach);
        Hit seen = trace(lift, r, span.x, span.y);  // no evaluations where it leaves the box at once
        // A reflection that runs out of steps is crawling along a wall: it sees no sky either.
        if (seen.found || seen.evals >= u_max_steps) light.sky = 0.0;
    }
    if (!u_shadows) return light;
    // Facing clearly away from the light, the ray towards it enters the surface within about
    // 20 lifts (it drops 0.1 lift per lift travelled, the surface bends away by far less over
    // that reach): the point is in its own shadow, and tracing the ray would only confirm it.
    light.visibility = dot(nf, u_light_dir) < -0.1 ? 0.0 : light_visibility(lift, u_light_dir, shadow_reach, SHADOW_SOFTNESS);
    return light;
}

vec3 background(vec3 rd, vec3 up) {
    float h = 0.5 + 0.5 * dot(rd, up);
    return mix(u_sky_bottom, u_sky_top, smoothstep(0.0, 1.0, h));
}

// The fill light: from the eye's side of the object and the other side of the picture from the
// key, a little below the horizon: the key mirrored in the view's vertical plane (its right
// component negated), its height cut to a fifth and negated, its depth component towards the
// eye by at least 0.3. Faces turned away from the key are lit by it instead of left flat.
vec3 fill_direction(vec3 key, vec3 up) {
    return normalize(-max(abs(dot(key, u_forward)), 0.3) * u_forward - dot(key, u_right) * u_right
                     - 0.2 * dot(key, up) * up);
}

// The rim light: from behind the object (away from the eye), above it, and on the fill's side.
vec3 rim_direction(vec3 key, vec3 up) {
    float side = dot(key, u_right) >= 0.0 ? 1.0 : -1.0;
    return normalize(0.75 * u_forward + 0.6 * up - 0.3 * side * u_right);
}

// The colour of a hit with normal n seen along rd, of colour `base`, lit by `light`:
//   base (KEY_WEIGHT key mix(0.6, 1, ao) + (FILL_WEIGHT fill + hemisphere) ao) + specular + rim
// with key = max((n.l + KEY_WRAP) / (1 + KEY_WRAP), 0) visibility, fill = max(n.fill, 0),
// hemisphere = mix(GROUND_LIGHT, SKY_LIGHT, (1 + n.up) / 2), specular the key's Blinn-Phong
// lobe, rim = (1 - n.v)^4 (RIM_SHEEN + RIM_WEIGHT max(n.rim, 0)) ao sky, n facing the eye.
vec3 shade(vec3 rd, vec3 n, vec3 base, vec3 up, Light light) {
    // Light the side that faces the eye; the stored normal keeps the field's orientation.
    vec3 nf = dot(n, rd) > 0.0 ? -n : n;
    float ao = light.ambient;
    // Wrapped diffuse reads as a broad, soft key light rather than a point.
    float key = max((dot(nf, u_light_dir) + KEY_WRAP) / (1.0 + KEY_WRAP), 0.0) * light.visibility;
    // The fill and the ambient come from broad parts of the sky, so the open fraction of the
    // hemisphere scales them; the key light is broad (wrapped), so occlusion dims it too, by up
    // to 40%: creases and tunnels darken. Its own visibility (the shadow) is the factor for the
    // light's centre.
    float fill = max(dot(nf, fill_direction(u_light_dir, up)), 0.0);
    vec3 ambient = mix(GROUND_LIGHT, SKY_LIGHT, 0.5 + 0.5 * dot(nf, up));
    vec3 halfway = normalize(u_light_dir - rd);
    float specular = pow(max(dot(nf, halfway), 0.0), 48.0) * 0.25 * key;
    float grazing = 1.0 - max(dot(nf, -rd), 0.0);
    float back = max(dot(nf, rim_direction(u_light_dir, up)), 0.0);
    float rim = pow(grazing, 4.0) * (RIM_SHEEN + RIM_WEIGHT * back) * ao * light.sky;
    return base * (KEY_WEIGHT * key * mix(0.6, 1.0, ao) + (FILL_WEIGHT * fill + ambient) * ao) + vec3(specular + rim);
}

// The air between the eye and a point t away: u_fog is its extinction per unit distance, and
// what it scatters towards the eye is the sky's light. The fraction of a point's light that
// reaches the eye:
float air_transmittance(float t) {
    return exp(-u_fog * t);
}

// A colour seen t away through the air, whose in-scattered light is `sky`.
vec3 seen_through_air(vec3 color, vec3 sky, float t) {
    return mix(sky, color, air_transmittance(t));
}

// Mean and Gaussian curvature of the level set through a point, from the field's gradient and
// Hessian there (docs/math.md §5); the mean curvature's sign follows the gradient.
vec2 curvatures(vec3 g, mat3 h) {
    float g2 = max(dot(g, g), 1e-30);
    float gl = sqrt(g2);
    float mean = (g2 * (h[0][0] + h[1][1] + h[2][2]) - dot(g, h * g)) / (2.0 * g2 * gl);
    // adj(h) of a symmetric matrix: the cofactors.
    mat3 adj = mat3(
        h[1][1] * h[2][2] - h[1][2] * h[2][1], h[0][2] * h[2][1] - h[0][1] * h[2][2], h[0][1] * h[1][2] - h[0][2] * h[1][1],
        h[1][2] * h[2][0] - h[1][0] * h[2][2], h[0][0] * h[2][2] - h[0][2] * h[2][0], h[0][2] * h[1][0] - h[0][0] * h[1][2],
        h[1][0] * h[2][1] - h[1][1] * h[2][0], h[0][1] * h[2][0] - h[0][0] * h[2][1], h[0][0] * h[1][1] - h[0][1] * h[1][0]);
    float gaussian = dot(g, adj * g) / (g2 * g2);
    return vec2(mean, gaussian);
}


// A polynomial in t of degree six with the coefficients c0..c6.
vec3 poly6(float t, vec3 c0, vec3 c1, vec3 c2, vec3 c3, vec3 c4, vec3 c5, vec3 c6) {
    return c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * c6)))));
}

// sRGB in [0, 1] to linear light.
vec3 srgb_to_linear(vec3 srgb) {
    srgb = clamp(srgb, 0.0, 1.0);
    return mix(srgb / 12.92, pow((srgb + 0.055) / 1.055, vec3(2.4)), step(0.04045, srgb));
}

// Magma (perceptually uniform), the same kind of fit as viridis below, linear light.
vec3 magma(float t) {
    t = clamp(t, 0.0, 1.0);
    return srgb_to_linear(poly6(t,
        vec3(-0.002136485053939582, -0.000749655052795221, -0.005386127855323933),
        vec3(0.2516605407371642, 0.6775232436837668, 2.494026599312351),
        vec3(8.353717279216625, -3.577719514958484, 0.3144679030132573),
        vec3(-27.66873308576866, 14.26473078096533, -13.64921318813922),
        vec3(52.17613981234068, -27.94360607168351, 12.94416944238394),
        vec3(-50.76852536473588, 29.04658282127291, 4.23415299384598),
        vec3(18.65570506591883, -11.48977351997711, -5.601961508734096)));
}

// Viridis (perceptually uniform), as a polynomial fit of the matplotlib table, linear light.
vec3 viridis(float t) {
    t = clamp(t, 0.0, 1.0);
    const vec3 c0 = vec3(0.2777273272234177, 0.005407344544966578, 0.3340998053353061);
    const vec3 c1 = vec3(0.1050930431085774, 1.404613529898575, 1.384590162594685);
    const vec3 c2 = vec3(-0.3308618287255563, 0.214847559468213, 0.09509516302823659);
    const vec3 c3 = vec3(-4.634230498983486, -5.799100973351585, -19.33244095627987);
    const vec3 c4 = vec3(6.228269936347081, 14.17993336680509, 56.69055260068105);
    const vec3 c5 = vec3(4.776384997670288, -13.74514537774601, -65.35303263337234);
    const vec3 c6 = vec3(-5.435455855934631, 4.645852612178535, 26.3124352495832);
    vec3 srgb = c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * c6)))));
    srgb = clamp(srgb, 0.0, 1.0);
    return mix(srgb / 12.92, pow((srgb + 0.055) / 1.055, vec3(2.4)), step(0.04045, srgb));
}

// The colormap --colormap names, at t in [0, 1], in linear light.
vec3 colormap(float t) {
    if (u_colormap == COLORMAP_MAGMA) return magma(t);
    if (u_colormap == COLORMAP_GRAY) return srgb_to_linear(vec3(clamp(t, 0.0, 1.0)));
    return viridis(t);
}
