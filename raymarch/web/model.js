// raymarch's explorer: raymarch.model and raymarch.gl.uniforms, ported. Each function takes the
// page's model tables (raymarch.web.page.model_tables) and Python's Scene.to_dict / Camera.to_dict
// shapes; tests/test_web.py checks them against Python, and selfCheck does on start-up.

import { capped, declared } from "./declared.js";
import { add, cross, has, norm, normalize, real, roundHalfEven, scale, sub } from "./vec.js";

/** Which of a surface's programs the scene needs (raymarch.web.page._surface writes each one):
 * a sheet or solid is drawn through the nodal engine, with caps. */
export function programKind(model, scene) {
    return (capped(model, scene) ? "solid" : "bare") + (scene.color_by === "true-distance" ? "_true" : "");
}

/** Scene.period: the page's model gives each surface's period, fixed or "ratio" (2 r / s). */
export function period(model, scene) {
    const p = model.surfaces[scene.surface].period;
    if (p === "ratio") return scene.s > 0.0 ? 2.0 * scene.r / scene.s : null;
    return p;
}

/** Scene.clip_half_size: the cube of bounds (a scene with a box asks clipBox). */
export function clipHalfSize(model, scene) {
    if (scene.bounds === "cell") {
        const p = period(model, scene);
        return p === null ? null : p / 2.0;
    }
    return scene.bounds;
}

/** Scene.clip_box: the low and high corners of the box, or of the cube of bounds; null unbounded. */
export function clipBox(model, scene) {
    if (scene.box !== null && scene.box !== undefined) return [scene.box.slice(0, 3), scene.box.slice(3, 6)];
    const half = clipHalfSize(model, scene);
    return half === null ? null : [[-half, -half, -half], [half, half, half]];
}

/** raymarch.gl.uniforms.box_uniforms: the clip box's centre and half-sizes, and its largest half-size (-1: none). */
export function boxUniforms(box) {
    if (box === null) return { u_bounds: -1.0, u_box_center: [0.0, 0.0, 0.0], u_box_half: [0.0, 0.0, 0.0] };
    const [low, high] = box;
    const half = high.map((x, i) => (x - low[i]) / 2.0);
    return { u_bounds: Math.max(...half), u_box_center: low.map((x, i) => (x + high[i]) / 2.0), u_box_half: half };
}

/** raymarch.gl.uniforms.shader_surface: surfaces drawn through the nodal engine are SURFACE_NODAL. */
export function shaderSurface(model, scene) {
    return model.surfaces[scene.surface].shader[programKind(model, scene)];
}

/** The generated GLSL (raymarch.gl.nodal.nodal_prelude) the scene's program is compiled with. */
export function prelude(model, scene) {
    return model.surfaces[scene.surface].prelude[programKind(model, scene)];
}

/** raymarch.model.camera.in_range_of_squares: scaled by the largest component only where squares would underflow or overflow. */
export function inRangeOfSquares(v) {
    const largest = Math.max(...v.map(Math.abs));
    return largest > 0.0 && !(largest > 1e-150 && largest < 1e150) ? v.map((x) => x / largest) : v;
}

/** Camera.basis: unit forward, right and up (right = forward x up). */
export function basis(camera) {
    const forward = normalize(sub(camera.target, camera.eye));
    const right = normalize(cross(forward, inRangeOfSquares(camera.up)));
    return [forward, right, cross(right, forward)];
}

/** Camera.tan_half_fov (math.radians multiplies by pi / 180). */
export function tanHalfFov(camera) {
    return Math.tan(camera.fov * (Math.PI / 180.0) / 2.0);
}

export function pixelAngle(camera, height) {
    return 2.0 * tanHalfFov(camera) / Math.max(height, 1);
}

/** raymarch.model.lighting.camera_light. */
export function cameraLight(camera) {
    const [f, r, u] = basis(camera);
    return normalize(add(add(scale(f, -0.55), scale(r, 0.45)), scale(u, 0.70)));
}

/** raymarch.gl.uniforms.shader_eye: the eye folded into the period cell around the origin. */
export function shaderEye(model, scene, camera) {
    let eye = camera.eye.slice();
    let cells = [0.0, 0.0, 0.0];
    const p = period(model, scene);
    if (clipBox(model, scene) === null && p !== null) {
        cells = eye.map((x) => roundHalfEven(x / p));
        eye = eye.map((x, i) => x - p * cells[i]);
    }
    return [eye, cells];
}

export function srgbToLinear(color) {
    return color.map((c) => (c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4)));
}

/** raymarch.gl.uniforms.feature_scale. */
export function featureScale(model, scene) {
    const p = period(model, scene);
    return p !== null ? p / 4.0 : scene.r;
}

/** raymarch.model.minimal.blend_weights for the true minimal surfaces, else (0, 0). */
export function blendWeights(model, scene) {
    const scales = model.blend_scales[scene.surface];
    return scales ? [(1.0 - scene.blend) / scales[0], scene.blend / scales[1]] : [0.0, 0.0];
}

/** raymarch.model.declare.declared_uniforms: the uniforms owner's declared fields feed, each through its transform. */
export function declaredUniforms(model, owner, values) {
    const uniforms = {};
    for (const param of declared(model, owner)) {
        if (param.uniform === null) continue;
        const value = values[param.name];
        uniforms[param.uniform] = param.transform === "index" ? param.spec.words.indexOf(value)
            : param.transform === "linear" ? srgbToLinear(value) : param.transform === "bool" ? Boolean(value) : real(value);
    }
    return uniforms;
}

/** raymarch.gl.uniforms.scene_uniforms: the declared ones, and those computed from several fields. */
export function sceneUniforms(model, scene) {
    const p = real(scene.p);
    return {
        ...declaredUniforms(model, "scene", scene),
        ...boxUniforms(clipBox(model, scene)),
        u_surface: shaderSurface(model, scene),
        u_solid_sign: scene.solid === "positive" ? 1.0 : scene.solid === "negative" ? -1.0 : 0.0,
        u_caps: capped(model, scene),
        u_color_range: scene.color_range || [0.0, 1.0],
        u_blend_weights: blendWeights(model, scene),
        u_power: Number.isFinite(p) ? p : 1.0,
        u_power_inf: !Number.isFinite(p),
        u_period: period(model, scene) || 0.0,
        u_feature_scale: featureScale(model, scene),
        u_ao_radius: scene.ao_radius === null || scene.ao_radius === undefined ? featureScale(model, scene) : scene.ao_radius,
        u_texture_on: scene.texture !== null,
        u_texture: 0,
    };
}

/** raymarch.gl.uniforms.camera_uniforms. */
export function cameraUniforms(model, scene, camera, size) {
    const [forward, right, up] = basis(camera);
    const light = scene.light === null ? cameraLight(camera) : scene.light;
    const [eye, cells] = shaderEye(model, scene, camera);
    return {
        u_resolution: [size[0], size[1]],
        u_eye: eye,
        u_lattice_offset: cells,
        u_pixel_angle: pixelAngle(camera, size[1]),
        u_forward: forward,
        u_right: right,
        u_up: up,
        u_tan_half_fov: tanHalfFov(camera),
        ...declaredUniforms(model, "camera", camera),
        u_light_dir: scale(light, 1.0 / norm(light)),
    };
}

/** Tracing.tolerance_for. */
export function toleranceFor(tracing, camera, size) {
    if (tracing.tolerance !== null && tracing.tolerance !== undefined) return tracing.tolerance;
    return Math.min(Math.max(0.25 * pixelAngle(camera, size[1]), 1e-6), 1e-2);
}

/** raymarch.gl.uniforms.tracing_uniforms. */
export function tracingUniforms(model, tracing, camera, size) {
    return {
        u_tracer: model.tracers[tracing.tracer],
        u_max_steps: tracing.max_steps,
        u_refine_steps: tracing.refine_steps,
        u_tolerance: toleranceFor(tracing, camera, size),
    };
}

/** raymarch.model.lighting.ao_samples: directions of occlusion in each pass of a still of ssaa x ssaa. */
export function aoSamples(model, ssaa = 1) {
    const passes = Math.max(ssaa, 1) ** 2;
    return Math.max(model.ao_samples.least, Math.ceil(model.ao_samples.still / passes));
}

/** raymarch.gl.uniforms.frame_uniforms: every uniform of one pass over a picture of size. */
export function frameUniforms(model, scene, camera, size, tracing, output, ssaa = 1, ao = model.ao_samples.still) {
    return {
        ...sceneUniforms(model, scene),
        ...cameraUniforms(model, scene, camera, size),
        ...tracingUniforms(model, tracing, camera, size),
        u_output: output,
        u_ssaa: ssaa,
        u_ao_samples: ao,
        u_ao_pass: 0,
        u_ao_passes: 1,
        u_pixel_offset: [0.0, 0.0],
        u_subpixel: [0.0, 0.0],
    };
}

/** raymarch.gl.shaders.with_defines: defines after the header, then the prelude (generated GLSL). */
export function withDefines(source, defines, prelude = "") {
    const lines = source.split("\n");
    let index = lines.findIndex((line) => line.trim().startsWith("#version"));
    while (index + 1 < lines.length && lines[index + 1].startsWith("precision ")) index += 1;
    const extra = Object.entries(defines).map(([key, value]) => `#define ${key} ${value}`);
    if (prelude) extra.push(prelude);
    return [...lines.slice(0, index + 1), ...extra, ...lines.slice(index + 1)].join("\n");
}

/** Renderer._variant: what a program is specialised for. */
export function variant(model, scene, tracing, output, ao = null) {
    const defines = {
        SURFACE_FIXED: shaderSurface(model, scene),
        OUTPUT_FIXED: output,
        TRACER_FIXED: model.tracers[tracing.tracer],
        TEXTURE_FIXED: scene.texture !== null ? 1 : 0,
    };
    if (ao === 0) defines.AO_SAMPLES_FIXED = 0;  // a moving frame: compiled without occlusion (Renderer._variant)
    return defines;
}

/** The largest difference between Python's uniforms in config and frameUniforms' (0: the port agrees). */
export function selfCheck(config) {
    const python = config.uniforms;
    const mine = frameUniforms(config.model, config.scene, config.camera, config.size, config.tracing, config.model.outputs.color);
    let worst = 0;
    const missing = Object.keys(python).filter((k) => !has(mine, k)).concat(Object.keys(mine).filter((k) => !has(python, k)));
    if (missing.length) return { worst: Infinity, missing };
    for (const [key, value] of Object.entries(python)) {
        const a = [value].flat().map(Number), b = [mine[key]].flat().map(Number);
        if (a.length !== b.length) return { worst: Infinity, missing: [key] };
        a.forEach((x, i) => { worst = Math.max(worst, Math.abs(x - b[i]) / Math.max(1, Math.abs(x))); });
    }
    return { worst, missing };
}

