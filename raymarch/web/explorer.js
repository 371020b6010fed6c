// raymarch's explorer: the desktop's shaders drawn with WebGL2, in a page of its own
// (`raymarch export-html`) or in a notebook (raymarch.web.widget.Explorer, through anywidget).
//
// Everything a frame needs comes in one config object written by raymarch/web/page.py: the
// GLSL of shaders/ in the "es" dialect, the tables of raymarch.model (surfaces, parameters,
// tracers, pattern modes), the pattern images as data: URLs, the scene and camera, and the
// uniforms Python's raymarch.gl.uniforms.frame_uniforms gives for them (checked against
// frameUniforms below on start-up; tests/test_web.py checks many more).
//
// The script interface (docs/web.md): the root element's data-raymarch is "drawing" while work
// is under way and "ready" once the full-resolution, fully supersampled frame is on the
// canvas; window.raymarch.set({...}) and .state() in the standalone page.

import { Fitter, bindGestures, fitSize } from "./viewport.js";
import { crc32, recordControl, recordFrames, recordDownload, sweepValue, zipStored } from "./record.js";

// ---- raymarch.model, ported -------------------------------------------------------------------

const TAU = 2.0 * Math.PI;

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => Math.sqrt(dot(a, a));
const normalize = (a) => { const n = norm(a); return [a[0] / n, a[1] / n, a[2] / n]; };
const clamp = (x, lo, hi) => Math.min(Math.max(x, lo), hi);
/** A table's own entry only: a name such as "constructor" or "__proto__" is not in any table. */
const has = (table, name) => typeof name === "string" && table !== null && typeof table === "object" && Object.hasOwn(table, name);

/** Rotation of v about the unit axis k by angle (Rodrigues). */
function rotate(v, k, angle) {
    const c = Math.cos(angle), s = Math.sin(angle);
    return add(add(scale(v, c), scale(cross(k, v), s)), scale(k, dot(k, v) * (1.0 - c)));
}

/** numpy's round: halves to even. */
function roundHalfEven(x) {
    return Math.abs(x % 1) === 0.5 ? 2.0 * Math.round(x / 2.0) : Math.round(x);
}

/** A parameter value as a number: Scene.to_dict writes an infinite p as "inf". */
function real(value) {
    return value === "inf" ? Infinity : value;
}

/** Whether the scene is drawn as a sheet or a solid (through the nodal engine, with caps). */
function asSolid(scene) {
    return scene.thickness > 0.0 || scene.solid !== null;
}

/** Which of a surface's programs the scene needs (raymarch.web.page._surface writes each one). */
function programKind(scene) {
    return (asSolid(scene) ? "solid" : "bare") + (scene.color_by === "true-distance" ? "_true" : "");
}

/** Scene.period: the page's model gives each surface's period, fixed or "ratio" (2 r / s). */
export function period(model, scene) {
    const p = model.surfaces[scene.surface].period;
    if (p === "ratio") return scene.s > 0.0 ? 2.0 * scene.r / scene.s : null;
    return p;
}

/** Scene.clip_half_size. */
export function clipHalfSize(model, scene) {
    if (scene.bounds === "cell") {
        const p = period(model, scene);
        return p === null ? null : p / 2.0;
    }
    return scene.bounds;
}

/** raymarch.gl.uniforms.shader_surface: surfaces drawn through the nodal engine are SURFACE_NODAL. */
export function shaderSurface(model, scene) {
    return model.surfaces[scene.surface].shader[programKind(scene)];
}

/** The generated GLSL (raymarch.gl.nodal.nodal_prelude) the scene's program is compiled with. */
export function prelude(model, scene) {
    return model.surfaces[scene.surface].prelude[programKind(scene)];
}

/** raymarch.model.camera.in_range_of_squares: scaled by the largest component only where squares would underflow or overflow. */
function inRangeOfSquares(v) {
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
    if (clipHalfSize(model, scene) === null && p !== null) {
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

/** raymarch.gl.uniforms.scene_uniforms. */
export function sceneUniforms(model, scene) {
    const bounds = clipHalfSize(model, scene);
    const p = real(scene.p);
    return {
        u_surface: shaderSurface(model, scene),
        u_thickness: scene.thickness,
        u_solid_sign: scene.solid === "positive" ? 1.0 : scene.solid === "negative" ? -1.0 : 0.0,
        u_caps: asSolid(scene),
        u_cap_color: srgbToLinear(scene.cap_color),
        u_color_by: model.color_by.indexOf(scene.color_by),
        u_color_range: scene.color_range || [0.0, 1.0],
        u_colormap: model.colormaps.indexOf(scene.colormap),
        u_blend_weights: blendWeights(model, scene),
        u_level: scene.c,
        u_squareness: scene.s,
        u_radius: scene.r,
        u_overshoot: scene.h,
        u_power: Number.isFinite(p) ? p : 1.0,
        u_power_inf: !Number.isFinite(p),
        u_bounds: bounds === null ? -1.0 : bounds,
        u_period: period(model, scene) || 0.0,
        u_color_positive: srgbToLinear(scene.color_positive),
        u_color_negative: srgbToLinear(scene.color_negative),
        u_sky_top: srgbToLinear(scene.sky_top),
        u_sky_bottom: srgbToLinear(scene.sky_bottom),
        u_fog: scene.fog,
        u_feature_scale: featureScale(model, scene),
        u_shadows: Boolean(scene.shadows),
        u_ao_radius: scene.ao_radius === null || scene.ao_radius === undefined ? featureScale(model, scene) : scene.ao_radius,
        u_ground: Boolean(scene.ground),
        u_texture_on: scene.texture !== null,
        u_texture_mode: model.texture_modes.indexOf(scene.texture_mode),
        u_texture_kind: model.texture_kinds.indexOf(scene.texture_kind),
        u_colors: scene.colors,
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
        u_far: camera.far,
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

// ---- Python's text: float repr, json.dumps(sort_keys=True), shlex.quote ------------------------

/** repr(float(x)) as Python writes it: the shortest digits that read back, 'e' past 1e16. */
export function pyRepr(x) {
    if (Number.isNaN(x)) return "nan";
    if (x === Infinity) return "inf";
    if (x === -Infinity) return "-inf";
    if (x === 0) return Object.is(x, -0) ? "-0.0" : "0.0";
    const [mantissa, exponentText] = x.toExponential().split("e");
    const exponent = parseInt(exponentText, 10);
    const sign = mantissa.startsWith("-") ? "-" : "";
    const digits = mantissa.replace("-", "").replace(".", "");
    if (exponent >= -4 && exponent < 16) {
        if (exponent < 0) return `${sign}0.${"0".repeat(-exponent - 1)}${digits}`;
        if (digits.length <= exponent + 1) return `${sign}${digits}${"0".repeat(exponent + 1 - digits.length)}.0`;
        return `${sign}${digits.slice(0, exponent + 1)}.${digits.slice(exponent + 1)}`;
    }
    const lead = digits.length > 1 ? `${digits[0]}.${digits.slice(1)}` : digits;
    return `${sign}${lead}e${exponent < 0 ? "-" : "+"}${String(Math.abs(exponent)).padStart(2, "0")}`;
}

function pyString(text) {
    let out = '"';
    for (const ch of text) {
        const code = ch.codePointAt(0);
        if (ch === '"') out += '\\"';
        else if (ch === "\\") out += "\\\\";
        else if (ch === "\n") out += "\\n";
        else if (ch === "\r") out += "\\r";
        else if (ch === "\t") out += "\\t";
        else if (ch === "\b") out += "\\b";
        else if (ch === "\f") out += "\\f";
        else if (code < 0x20 || code > 0x7e) {
            for (let i = 0; i < ch.length; i += 1) out += "\\u" + ch.charCodeAt(i).toString(16).padStart(4, "0");
        } else out += ch;
    }
    return out + '"';
}

/** json.dumps(value, sort_keys=True); numbers under the keys in ints are Python ints, others floats. */
export function pyJson(value, ints = new Set(), key = null) {
    if (value === null || value === undefined) return "null";
    if (value === true) return "true";
    if (value === false) return "false";
    if (typeof value === "number") {
        if (ints.has(key) && Number.isInteger(value)) return String(value);
        if (Number.isNaN(value)) return "NaN";
        if (!Number.isFinite(value)) return value > 0 ? "Infinity" : "-Infinity";
        return pyRepr(value);
    }
    if (typeof value === "string") return pyString(value);
    if (Array.isArray(value)) return "[" + value.map((v) => pyJson(v, ints, key)).join(", ") + "]";
    const keys = Object.keys(value).sort();
    return "{" + keys.map((k) => `${pyString(k)}: ${pyJson(value[k], ints, k)}`).join(", ") + "}";
}

/** shlex.quote. */
export function shellQuote(text) {
    if (!text) return "''";
    if (/^[A-Za-z0-9_@%+=:,./-]+$/.test(text)) return text;
    return "'" + text.replace(/'/g, "'\"'\"'") + "'";
}

const sameVector = (a, b) => a.length === b.length && a.every((x, i) => x === b[i]);

/** raymarch.io.metadata.reproduce_command: a `raymarch render` line that draws the picture again
 * (defaults holds Scene().to_dict() and the default tracing). */
export function reproduceCommand(model, defaults, scene, camera, size, ssaa = 1, tracing = null) {
    const vec = (v) => v.map(pyRepr).join(",");
    const parts = ["raymarch", "render", `--surface ${scene.surface}`];
    if (scene.formula !== null) parts.push(`--formula ${shellQuote(scene.formula)}`);
    for (const name of model.surfaces[scene.surface].parameters) parts.push(`--${name} ${pyRepr(real(scene[name]))}`);
    const bounds = scene.bounds;
    parts.push(`--bounds ${bounds === null ? "none" : typeof bounds === "number" ? pyRepr(bounds) : bounds}`);
    if (scene.thickness) parts.push(`--thickness ${pyRepr(scene.thickness)}`);
    if (scene.solid !== null) parts.push(`--solid ${scene.solid}`);
    if (scene.fog) parts.push(`--fog ${pyRepr(scene.fog)}`);
    if (!scene.shadows) parts.push("--no-shadows");
    if (scene.ao_radius !== null && scene.ao_radius !== undefined) parts.push(`--ao-radius ${pyRepr(scene.ao_radius)}`);
    if (scene.ground) parts.push("--ground");
    if (scene.outline) parts.push(`--outline ${scene.outline}`);
    if (scene.light !== null) parts.push(`--light=${vec(scene.light)}`);
    for (const name of ["color_positive", "color_negative", "cap_color"]) {
        if (!sameVector(scene[name], defaults.scene[name])) parts.push(`--${name.replace("_", "-")}=${vec(scene[name])}`);
    }
    if (scene.transparent) parts.push("--background transparent");
    else if (sameVector(scene.sky_top, scene.sky_bottom) && !sameVector(scene.sky_top, defaults.scene.sky_top)) {
        parts.push(`--background=${vec(scene.sky_top)}`);
    } else if (!sameVector(scene.sky_top, defaults.scene.sky_top) || !sameVector(scene.sky_bottom, defaults.scene.sky_bottom)) {
        parts.push(`--background=${vec(scene.sky_top)},${vec(scene.sky_bottom)}`);
    }
    if (scene.color_by !== "side") {
        parts.push(`--color-by ${scene.color_by}`);
        if (scene.color_range !== null) parts.push(`--color-range=${vec(scene.color_range)}`);
        if (scene.colormap !== defaults.scene.colormap) parts.push(`--colormap ${scene.colormap}`);
    }
    if (scene.texture !== null) {
        parts.push(`--texture ${shellQuote(scene.texture)}`, `--texture-kind ${scene.texture_kind}`,
                   `--texture-mode ${scene.texture_mode}`);
    }
    if (scene.colors) parts.push(`--colors ${scene.colors}`);
    parts.push(`--eye=${vec(camera.eye)}`, `--target=${vec(camera.target)}`, `--up=${vec(camera.up)}`,
               `--fov ${pyRepr(camera.fov)}`, `--far ${pyRepr(camera.far)}`, `--size ${size[0]}x${size[1]}`);
    const t = tracing, d = defaults.tracing;
    if (t && (t.tracer !== d.tracer || t.max_steps !== d.max_steps || t.refine_steps !== d.refine_steps || t.tolerance !== d.tolerance)) {
        parts.push(`--tracer ${t.tracer}`, `--max-steps ${t.max_steps}`);
        if (t.refine_steps !== d.refine_steps) parts.push(`--refine-steps ${t.refine_steps}`);
        if (t.tolerance !== null) parts.push(`--tolerance ${pyRepr(t.tolerance)}`);
    }
    parts.push(`--ssaa ${ssaa}`);
    return parts.join(" ");
}

/** The text chunks of a raymarch PNG (raymarch.io.metadata.png_metadata), in its order; extra
 * joins raymarch:render as picture_metadata's extra does (a recorded frame's record). */
export function pngMetadata(model, defaults, version, scene, camera, size, ssaa, tracing, rendererName, extra = null) {
    const render = {
        size: [size[0], size[1]], aov: "color", ssaa, tracer: tracing.tracer, max_steps: tracing.max_steps,
        refine_steps: tracing.refine_steps, tolerance: tracing.tolerance === undefined ? null : tracing.tolerance, renderer: rendererName.slice(0, 256),
        ...(extra || {}),
    };
    const ints = new Set(["colors", "outline", "size", "ssaa", "max_steps", "refine_steps", "frame", "frames"]);
    return [
        ["raymarch:scene", pyJson(scene, ints)],
        ["raymarch:camera", pyJson(camera, ints)],
        ["raymarch:render", pyJson(render, ints)],
        ["raymarch:version", version],
        ["raymarch:command", reproduceCommand(model, defaults, scene, camera, size, ssaa, tracing)],
        ["Software", `raymarch ${version}`],
    ];
}

// ---- PNG with text chunks ---------------------------------------------------------------------

function chunk(type, body) {
    const out = new Uint8Array(12 + body.length);
    const view = new DataView(out.buffer);
    view.setUint32(0, body.length);
    for (let i = 0; i < 4; i += 1) out[4 + i] = type.charCodeAt(i);
    out.set(body, 8);
    view.setUint32(8 + body.length, crc32(out.subarray(4, 8 + body.length)));
    return out;
}

function latin1(text) {
    const out = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i += 1) out[i] = text.charCodeAt(i);
    return out;
}

/** A tEXt chunk, or iTXt (uncompressed UTF-8) when the text is not Latin-1, as raymarch.io.png.text_chunk. */
function textChunk(key, value) {
    if (/^[\u0000-\u00ff]*$/.test(value)) return chunk("tEXt", latin1(`${key}\u0000${value}`));
    const head = latin1(`${key}\u0000\u0000\u0000\u0000\u0000`);
    const text = new TextEncoder().encode(value);
    const body = new Uint8Array(head.length + text.length);
    body.set(head);
    body.set(text, head.length);
    return chunk("iTXt", body);
}

async function deflate(bytes) {
    const stream = new Blob([bytes]).stream().pipeThrough(new CompressionStream("deflate"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
}

/** An 8-bit RGB or RGBA PNG of rows top first, with text chunks [[key, value], ...]. */
export async function encodePng(width, height, channels, pixels, text) {
    const stride = width * channels;
    const raw = new Uint8Array(height * (stride + 1));
    for (let y = 0; y < height; y += 1) raw.set(pixels.subarray(y * stride, (y + 1) * stride), y * (stride + 1) + 1);
    const header = new Uint8Array(13);
    const view = new DataView(header.buffer);
    view.setUint32(0, width);
    view.setUint32(4, height);
    header.set([8, channels === 3 ? 2 : 6, 0, 0, 0], 8);
    const parts = [new Uint8Array([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), chunk("IHDR", header)];
    for (const [key, value] of text) parts.push(textChunk(key, value));
    parts.push(chunk("IDAT", await deflate(raw)), chunk("IEND", new Uint8Array(0)));
    const out = new Uint8Array(parts.reduce((n, p) => n + p.length, 0));
    let at = 0;
    for (const part of parts) { out.set(part, at); at += part.length; }
    return out;
}

function base64Bytes(text) {
    const binary = atob(text);
    const out = new Uint8Array(binary.length);
    for (let i = 0; i < binary.length; i += 1) out[i] = binary.charCodeAt(i);
    return out;
}

function bytesBase64(bytes) {
    let binary = "";
    for (let i = 0; i < bytes.length; i += 0x8000) binary += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
    return btoa(binary);
}

// ---- values of the options --------------------------------------------------------------------

class OptionError extends Error {
    constructor(option, detail) {
        super(`--${option.replace(/_/g, "-")}: ${detail}`);
        this.option = option;
    }
}

function toNumber(option, value) {
    if (typeof value === "number") return value;
    if (typeof value === "string") {
        const text = value.trim().toLowerCase();
        if (text === "inf" || text === "infinity" || text === "+inf") return Infinity;
        if (text !== "" && !Number.isNaN(Number(text))) return Number(text);
    }
    throw new OptionError(option, `${JSON.stringify(value)} is not a number`);
}

function toFinite(option, value) {
    const x = toNumber(option, value);
    if (!Number.isFinite(x)) throw new OptionError(option, `${x} must be a finite number`);
    return x;
}

function toVector(option, value, limits = null) {
    const items = typeof value === "string" ? value.split(",") : value;
    if (!Array.isArray(items) || items.length !== 3) throw new OptionError(option, `${JSON.stringify(value)} is not X,Y,Z`);
    const vector = items.map((x) => toFinite(option, x));
    if (limits !== null && !vector.every((x) => Math.abs(x) <= limits.coordinate)) {
        throw new OptionError(option, `${vector.join(",")}: each component must be within ±${limits.coordinate_text}`);
    }
    return vector;
}

function toBoolean(option, value) {
    if (typeof value === "boolean") return value;
    const text = String(value).trim().toLowerCase();
    if (["1", "true", "yes", "on"].includes(text)) return true;
    if (["0", "false", "no", "off"].includes(text)) return false;
    throw new OptionError(option, `${JSON.stringify(value)} is not true or false`);
}

function toColor(option, value) {
    if (typeof value === "string" && /^#[0-9a-fA-F]{6}$/.test(value.trim())) {
        const hex = value.trim();
        return [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16) / 255.0);
    }
    const rgb = toVector(option, value);
    if (!rgb.every((x) => x >= 0.0 && x <= 1.0)) throw new OptionError(option, `${rgb} must be three numbers in [0, 1]`);
    return rgb;
}

/** raymarch.cli.options.parse_background: one colour, or the sky's top and bottom (#rrggbb,#rrggbb or six numbers). */
function toBackground(value) {
    const parts = typeof value === "string" ? value.split(",") : Array.isArray(value) ? value : null;
    if (parts !== null && parts.length === 2) return [toColor("background", parts[0]), toColor("background", parts[1])];
    if (parts !== null && parts.length === 6) return [toColor("background", parts.slice(0, 3)), toColor("background", parts.slice(3))];
    const color = toColor("background", value);
    return [color, color.slice()];
}

function describeRange(parameter) {
    const low = `${parameter.low_open ? "(" : "["}${parameter.low}`;
    const high = parameter.allow_infinity ? "inf]" : parameter.high === null ? "inf)" : `${parameter.high}]`;
    return `${low}, ${high}`;
}

/** Parameter.check: a value in the parameter's range, infinity only where it is allowed. */
function checkParameter(parameter, value) {
    const x = toNumber(parameter.name, value);
    if (Number.isNaN(x) || (x === Infinity && !parameter.allow_infinity) || x === -Infinity) {
        throw new OptionError(parameter.name, `${x} is not allowed; ${parameter.meaning} must be in ${describeRange(parameter)}`);
    }
    const high = parameter.high === null ? Infinity : parameter.high;
    const tooLow = parameter.low_open ? x <= parameter.low : x < parameter.low;
    if (tooLow || x > high) throw new OptionError(parameter.name, `${x} is outside ${describeRange(parameter)} (the ${parameter.meaning})`);
    return x === Infinity ? "inf" : x;
}

function checkBounds(value, limits) {
    if (value === null || value === undefined) return null;
    if (typeof value === "string") {
        const text = value.trim().toLowerCase();
        if (text === "none" || text === "unbounded") return null;
        if (text === "cell") return "cell";
    }
    const half = toNumber("bounds", value);
    if (!Number.isFinite(half) || half <= 0.0 || half > limits.bounds) {
        throw new OptionError("bounds", `${value} is outside (0, ${limits.bounds_text}]; use 'none' for the unbounded lattice`);
    }
    return half;
}

function checkLight(value) {
    if (value === null || value === undefined) return null;
    if (typeof value === "string" && ["camera", "none", ""].includes(value.trim().toLowerCase())) return null;
    const xyz = inRangeOfSquares(toVector("light", value));  // raymarch.model.scene._check_light
    const n = Math.sqrt(xyz[0] * xyz[0] + xyz[1] * xyz[1] + xyz[2] * xyz[2]);
    if (!(n > 0.0) || !Number.isFinite(n)) throw new OptionError("light", `${xyz} has no direction`);
    if (Math.abs(n - 1.0) <= 4.0 * Number.EPSILON) return xyz;  // a unit vector stays itself (Python's UNIT_SLACK)
    return [xyz[0] / n, xyz[1] / n, xyz[2] / n];
}

function checkCamera(camera) {
    if (!(camera.fov > 0.0 && camera.fov < 180.0)) throw new OptionError("fov", `${camera.fov} is outside (0, 180) degrees`);
    if (!(camera.far > 0.0 && Number.isFinite(camera.far))) throw new OptionError("far", `${camera.far} is outside (0, inf)`);
    const forward = sub(camera.target, camera.eye);
    if (norm(forward) === 0.0) throw new OptionError("eye", "eye equals target; the camera needs a direction to look in");
    const up = inRangeOfSquares(camera.up);
    if (norm(cross(forward, up)) <= 1e-9 * norm(forward) * norm(up)) {
        throw new OptionError("up", `${camera.up} is zero or parallel to the viewing direction`);
    }
}

function parseSize(value) {
    const items = typeof value === "string" ? value.toLowerCase().split("x") : value;
    if (!Array.isArray(items) || items.length !== 2) throw new OptionError("size", `${JSON.stringify(value)} is not WIDTHxHEIGHT`);
    const size = items.map((x) => toNumber("size", x));
    if (!size.every((x) => Number.isInteger(x) && x >= 1)) throw new OptionError("size", `${value} is not WIDTHxHEIGHT in whole numbers`);
    return size;
}

/** raymarch.model.budget.check_budget's sample limit: what export-html refuses, the page refuses. */
function checkSamples(size, ssaa, limits) {
    const samples = size[0] * size[1] * ssaa * ssaa;
    if (samples > limits.samples) {
        throw new OptionError("size", `${size[0]}x${size[1]} with --ssaa ${ssaa} is ${samples.toLocaleString("en-US")} samples, more than the ` +
                                      `${limits.samples.toLocaleString("en-US")} (2^28) one picture may trace; lower --size or --ssaa`);
    }
}

// ---- drawing ----------------------------------------------------------------------------------

class MissingWebGL2 extends Error {}

const CONTEXT = { preserveDrawingBuffer: true, antialias: false, premultipliedAlpha: false, alpha: true,
                  depth: false, stencil: false, powerPreference: "high-performance" };

/** One WebGL2 context and its programs, textures and targets; draws what Renderer draws. */
class WebRenderer {
    constructor(canvas, config) {
        const gl = canvas.getContext("webgl2", CONTEXT);
        if (!gl) throw new MissingWebGL2("this browser offers no WebGL2");
        this.gl = gl;
        this.config = config;
        this.model = config.model;
        this.programs = new Map();
        this.patterns = new Map();
        this.vao = gl.createVertexArray();
        const floatTargets = Boolean(gl.getExtension("EXT_color_buffer_float"));
        const floatBlend = floatTargets && Boolean(gl.getExtension("EXT_float_blend"));
        this.accumulation = floatBlend ? "float32" : floatTargets ? "float16" : "unorm8";
        const info = gl.getExtension("WEBGL_debug_renderer_info");
        this.name = `WebGL2 ${info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER)}`;
        this.maxSize = Math.min(gl.getParameter(gl.MAX_TEXTURE_SIZE), ...gl.getParameter(gl.MAX_VIEWPORT_DIMS));
        this.white = this._texture(1, 1, new Uint8Array([255, 255, 255, 255]));
        this.targets = null;
    }

    _texture(width, height, data) {
        const gl = this.gl;
        const texture = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, texture);
        gl.texImage2D(gl.TEXTURE_2D, 0, gl.SRGB8_ALPHA8, width, height, 0, gl.RGBA, gl.UNSIGNED_BYTE, data);
        gl.generateMipmap(gl.TEXTURE_2D);
        this._patternParameters();
        return { texture, size: width };
    }

    _patternParameters() {
        const gl = this.gl;
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    }

    /** The pattern's texture, as Renderer._texture_for makes it: sRGB texels, mipmapped. */
    pattern(name) {
        if (name === null) return Promise.resolve(this.white);
        if (!this.patterns.has(name)) this.patterns.set(name, this._loadPattern(name));
        return this.patterns.get(name);
    }

    async _loadPattern(name) {
        const entry = this.config.patterns[name];
        if (!entry) throw new Error(`unknown pattern ${name}`);
        const bytes = base64Bytes(entry.url.slice(entry.url.indexOf(",") + 1));
        // The PNG is stored flipped (raymarch.io.textures.for_gpu): its first row is t = 0.
        const bitmap = await createImageBitmap(new Blob([bytes], { type: "image/png" }),
                                               { premultiplyAlpha: "none", colorSpaceConversion: "none" });
        const gl = this.gl;
        const texture = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, texture);
        gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
        gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
        gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
        gl.texImage2D(gl.TEXTURE_2D, 0, gl.SRGB8_ALPHA8, gl.RGBA, gl.UNSIGNED_BYTE, bitmap);
        gl.generateMipmap(gl.TEXTURE_2D);
        this._patternParameters();
        const size = bitmap.width;
        bitmap.close();
        return { texture, size };
    }

    _compile(type, source, label) {
        const gl = this.gl;
        const shader = gl.createShader(type);
        gl.shaderSource(shader, source);
        gl.compileShader(shader);
        if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS) && !gl.isContextLost()) {
            const log = gl.getShaderInfoLog(shader);
            gl.deleteShader(shader);
            throw new Error(`${label} does not compile:\n${log}`);
        }
        return shader;
    }

    program(key, fragment) {
        if (this.programs.has(key)) return this.programs.get(key);
        const gl = this.gl;
        const vertex = this._compile(gl.VERTEX_SHADER, this.config.shaders.vertex, "fullscreen.vert");
        const frag = this._compile(gl.FRAGMENT_SHADER, fragment, key);
        const program = gl.createProgram();
        gl.attachShader(program, vertex);
        gl.attachShader(program, frag);
        gl.linkProgram(program);
        gl.deleteShader(vertex);
        gl.deleteShader(frag);
        if (!gl.getProgramParameter(program, gl.LINK_STATUS) && !gl.isContextLost()) {
            throw new Error(`${key} does not link:\n${gl.getProgramInfoLog(program)}`);
        }
        const uniforms = new Map();
        const count = gl.getProgramParameter(program, gl.ACTIVE_UNIFORMS) || 0;
        for (let i = 0; i < count; i += 1) {
            const info = gl.getActiveUniform(program, i);
            uniforms.set(info.name.replace(/\[0\]$/, ""), { location: gl.getUniformLocation(program, info.name), type: info.type });
        }
        const entry = { program, uniforms };
        this.programs.set(key, entry);
        return entry;
    }

    /** raymarch.gl.glpass.set_uniforms: every uniform the program reads, by its GLSL type. */
    setUniforms(entry, values) {
        const gl = this.gl;
        gl.useProgram(entry.program);
        for (const [name, value] of Object.entries(values)) {
            const uniform = entry.uniforms.get(name);
            if (!uniform) continue;
            const v = typeof value === "boolean" ? Number(value) : value;
            switch (uniform.type) {
                case gl.FLOAT: gl.uniform1f(uniform.location, v); break;
                case gl.FLOAT_VEC2: gl.uniform2f(uniform.location, v[0], v[1]); break;
                case gl.FLOAT_VEC3: gl.uniform3f(uniform.location, v[0], v[1], v[2]); break;
                case gl.FLOAT_VEC4: gl.uniform4f(uniform.location, v[0], v[1], v[2], v[3]); break;
                default: gl.uniform1i(uniform.location, v);
            }
        }
    }

    raymarchProgram(scene, tracing, output) {
        const defines = variant(this.model, scene, tracing, output);
        return this.program(`raymarch.frag ${JSON.stringify(defines)} ${scene.surface} ${programKind(scene)}`,
                            withDefines(this.config.shaders.fragment, defines, prelude(this.model, scene)));
    }

    /** The programs a frame of scene needs, compiled before the frame starts. */
    prepare(scene, tracing, ssaa) {
        this.raymarchProgram(scene, tracing, this.model.outputs.color);
        if (ssaa > 1) this.raymarchProgram(scene, tracing, this.model.outputs.linear);
        this.program("blit.frag", this.config.shaders.blit);
        this.program("resolve.frag", this.config.shaders.resolve);
    }

    /** Framebuffers for a picture of width x height: the sum of samples and the preview. */
    ensureTargets(width, height) {
        if (this.targets && this.targets.width === width && this.targets.height === height) return this.targets;
        const gl = this.gl;
        if (this.targets) {
            for (const t of [this.targets.sum, this.targets.preview]) { gl.deleteFramebuffer(t.framebuffer); gl.deleteTexture(t.texture); }
        }
        const formats = { float32: gl.RGBA32F, float16: gl.RGBA16F, unorm8: gl.RGBA8 };
        const make = (format, filter) => {
            const texture = gl.createTexture();
            gl.bindTexture(gl.TEXTURE_2D, texture);
            gl.texStorage2D(gl.TEXTURE_2D, 1, format, width, height);
            gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, filter);
            gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, filter);
            gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
            gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
            const framebuffer = gl.createFramebuffer();
            gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
            gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, texture, 0);
            const complete = gl.checkFramebufferStatus(gl.FRAMEBUFFER) === gl.FRAMEBUFFER_COMPLETE;
            gl.bindFramebuffer(gl.FRAMEBUFFER, null);
            return { texture, framebuffer, complete };
        };
        let sum = make(formats[this.accumulation], gl.NEAREST);
        if (!sum.complete && this.accumulation !== "unorm8") {
            gl.deleteFramebuffer(sum.framebuffer);
            gl.deleteTexture(sum.texture);
            this.accumulation = "unorm8";
            sum = make(gl.RGBA8, gl.NEAREST);
        }
        this.targets = { width, height, sum, preview: make(gl.RGBA8, gl.LINEAR) };
        return this.targets;
    }

    /** One pass of raymarch.frag over the picture of size, drawn into viewport of framebuffer. */
    draw({ scene, camera, tracing, size, output, subpixel = [0.0, 0.0], framebuffer = null, viewport, pattern, blend = null,
           ao = this.model.ao_samples.still, aoPass = [0, 1] }) {
        const gl = this.gl;
        const entry = this.raymarchProgram(scene, tracing, output);
        const uniforms = frameUniforms(this.model, scene, camera, size, tracing, output, 1, ao);
        uniforms.u_subpixel = subpixel;
        [uniforms.u_ao_pass, uniforms.u_ao_passes] = aoPass;  // this pass's share of each pixel's occlusion directions
        uniforms.u_texture_size = pattern.size;
        this.setUniforms(entry, uniforms);
        gl.activeTexture(gl.TEXTURE0);
        gl.bindTexture(gl.TEXTURE_2D, pattern.texture);
        // On the canvas an opaque scene keeps alpha 1 where rays miss (the colour pass writes coverage).
        const keepAlpha = framebuffer === null && !scene.transparent;
        if (keepAlpha) {
            gl.bindFramebuffer(gl.FRAMEBUFFER, null);
            gl.colorMask(false, false, false, true);
            gl.clearColor(0, 0, 0, 1);
            gl.enable(gl.SCISSOR_TEST);
            gl.scissor(viewport[0], viewport[1], viewport[2], viewport[3]);
            gl.clear(gl.COLOR_BUFFER_BIT);
            gl.disable(gl.SCISSOR_TEST);
            gl.colorMask(true, true, true, false);
        }
        this._run(framebuffer, viewport, blend);
        entry.drawn = true;  // later draws find it compiled (a first draw may compile it: SwiftShader does)
        if (keepAlpha) gl.colorMask(true, true, true, true);
    }

    _run(framebuffer, viewport, blend) {
        const gl = this.gl;
        gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
        gl.viewport(viewport[0], viewport[1], viewport[2], viewport[3]);
        if (blend) {
            gl.enable(gl.BLEND);
            gl.blendEquation(gl.FUNC_ADD);
            if (blend.constant !== undefined) gl.blendColor(0, 0, 0, blend.constant);
            gl.blendFuncSeparate(blend.rgb, gl.ONE, blend.alpha, gl.ONE);
        } else {
            gl.disable(gl.BLEND);
        }
        gl.bindVertexArray(this.vao);
        gl.drawArrays(gl.TRIANGLES, 0, 3);
        gl.bindVertexArray(null);
        gl.disable(gl.BLEND);
    }

    /** How a linear sample is added to the sum: as it is in float targets, scaled by 1/N^2 in 8 bits. */
    sampleBlend(transparent, samples) {
        const gl = this.gl;
        if (this.accumulation === "unorm8") return { rgb: gl.CONSTANT_ALPHA, alpha: gl.CONSTANT_ALPHA, constant: 1.0 / samples };
        return { rgb: transparent ? gl.SRC_ALPHA : gl.ONE, alpha: gl.ONE };
    }

    clearSum() {
        const gl = this.gl;
        gl.bindFramebuffer(gl.FRAMEBUFFER, this.targets.sum.framebuffer);
        gl.clearColor(0, 0, 0, 0);
        gl.clear(gl.COLOR_BUFFER_BIT);
        gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    }

    /** The mean of the first count of samples samples, to sRGB on the canvas. */
    resolve(count, samples, transparent) {
        const gl = this.gl;
        const entry = this.program("resolve.frag", this.config.shaders.resolve);
        const norm8 = this.accumulation === "unorm8";
        this.setUniforms(entry, { u_sum: 0, u_norm: norm8 ? samples / count : 1.0 / count,
                                  u_weighted: transparent && !norm8, u_alpha: transparent });
        gl.activeTexture(gl.TEXTURE0);
        gl.bindTexture(gl.TEXTURE_2D, this.targets.sum.texture);
        this._run(null, [0, 0, this.targets.width, this.targets.height], null);
    }

    /** The preview's first width x height texels stretched over the canvas (shaders/blit.frag). */
    blit(width, height) {
        const gl = this.gl;
        const entry = this.program("blit.frag", this.config.shaders.blit);
        this.setUniforms(entry, { u_image: 0, u_exact: false, u_target: [this.targets.width, this.targets.height],
                                  u_extent: [width, height] });
        gl.activeTexture(gl.TEXTURE0);
        gl.bindTexture(gl.TEXTURE_2D, this.targets.preview.texture);
        this._run(null, [0, 0, this.targets.width, this.targets.height], null);
    }

    /** A fence after everything asked so far. */
    sync() {
        const gl = this.gl;
        const sync = gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
        gl.flush();
        return sync;
    }

    /** Resolves once the GPU has passed sync, without blocking the page. */
    wait(sync) {
        const gl = this.gl;
        return new Promise((resolve, reject) => {
            const poll = () => {
                if (gl.isContextLost()) { reject(new Error("the WebGL context was lost")); return; }
                if (gl.clientWaitSync(sync, 0, 0) === gl.TIMEOUT_EXPIRED) { setTimeout(poll, 1); return; }
                gl.deleteSync(sync);
                resolve();
            };
            setTimeout(poll, 0);
        });
    }

    /** Resolves once the GPU has done everything asked so far. */
    fence() {
        return this.wait(this.sync());
    }

    drop(syncs) {
        for (const sync of syncs) this.gl.deleteSync(sync);
        syncs.length = 0;
    }

    /** The canvas as RGBA rows, top first. */
    pixels(width, height) {
        const gl = this.gl;
        gl.bindFramebuffer(gl.FRAMEBUFFER, null);
        const data = new Uint8Array(width * height * 4);
        gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, data);
        const rows = new Uint8Array(data.length);
        const stride = width * 4;
        for (let y = 0; y < height; y += 1) rows.set(data.subarray((height - 1 - y) * stride, (height - y) * stride), y * stride);
        return rows;
    }

    release() {
        const lose = this.gl.getExtension("WEBGL_lose_context");
        if (lose) lose.loseContext();
    }
}

// ---- the explorer -----------------------------------------------------------------------------

/** How long after the last drag, wheel turn or key the view counts as moving (previews). */
const MOVING_MS = 180;
/** What one band of a full-resolution pass, and a preview frame, should take. */
const BAND_SECONDS = 0.1;
const MAX_BANDS = 12;
/** Bands in flight at once: the GPU has the next while the page hears of the last. */
const IN_FLIGHT = 3;
const PREVIEW_SECONDS = 0.04;

const nextFrame = () => new Promise((resolve) => requestAnimationFrame(() => resolve()));

function element(tag, attributes = {}, children = []) {
    const node = document.createElement(tag);
    for (const [key, value] of Object.entries(attributes)) {
        if (key === "text") node.textContent = value;
        else if (key === "className") node.className = value;
        else node.setAttribute(key, value);
    }
    for (const child of children) node.append(child);
    return node;
}

const SCENE_OPTIONS = ["surface", "formula", "bounds", "thickness", "solid", "color_by", "color_range", "colormap", "fog", "shadows", "ao_radius", "texture",
                       "texture_kind", "texture_mode", "colors", "light", "color_positive", "color_negative", "sky_top",
                       "sky_bottom", "cap_color", "transparent", "ground", "outline"];
const CAMERA_OPTIONS = ["eye", "target", "up", "fov", "far"];
const OPTIONS = [...SCENE_OPTIONS, ...CAMERA_OPTIONS, "background", "size", "ssaa", "scene", "camera"];

/** The surface explorer in root: a canvas, a panel, the mouse and keys, and the frame loop. */
export class Explorer {
    constructor(root, config, options = {}) {
        this.root = root;
        this.config = config;
        this.model = config.model;
        this.standalone = Boolean(options.standalone);
        this.scene = structuredClone(config.scene);
        this.camera = structuredClone(config.camera);
        this.size = config.size.slice();
        this.ssaa = config.ssaa;
        this.tracing = config.tracing;
        this.listeners = [];
        this.waiters = [];
        this.version = 0;
        this.movingUntil = 0;
        this.running = false;
        this.failed = null;
        this.passSecondsPerPixel = null;  // full-resolution passes that ran whole ("ms a pass")
        this.workSecondsPerPixel = null;  // their work, without each band's own cost (band sizes)
        this.previewSecondsPerPixel = null;  // previews, whose fixed costs per frame count
        this.progress = "";
        this.keys = new Set();
        this.cleanups = [];
        this.wantedTexture = this.scene.texture;
        this._build();
        try {
            this.renderer = new WebRenderer(this.canvas, config);
        } catch (error) {
            this._fail(error);
            return;
        }
        this._listen(this.canvas, "webglcontextlost", (event) => { event.preventDefault(); this._fail(new Error("the WebGL context was lost")); });
        this.fitter = new Fitter(this, config.fit);
        this.fitter.apply();
        this._bindInput();
        if (this.standalone) this._bindFragment();
        this._changed(false, false);  // a link refused on opening stays said
    }

    // -- the script interface --------------------------------------------------------------------

    /** Scene and camera as raymarch PNGs store them (Scene.to_dict, Camera.to_dict). */
    state() {
        return { scene: structuredClone(this.scene), camera: structuredClone(this.camera) };
    }

    /** Size, supersampling, tracing and the GL renderer's name. */
    settings() {
        return { size: this.size.slice(), ssaa: this.ssaa, tracing: { ...this.tracing },
                 renderer: this.renderer ? this.renderer.name : null, accumulation: this.renderer ? this.renderer.accumulation : null,
                 last_frame: this.lastFrame || null, fit: Boolean(this.fitter && this.fitter.fitting) };
    }

    /** Change options (render's names, - or _), redraw, and return the new state. */
    set(changes, { moving = false, fitted = false } = {}) {
        const scene = { ...this.scene };
        const camera = { ...this.camera };
        let size = this.size, ssaa = this.ssaa, wanted = this.wantedTexture;
        const given = new Set();
        const apply = (rawKey, value) => {
            const key = rawKey.replace(/-/g, "_");
            given.add(key);
            if (key === "scene" || key === "camera") {
                if (value === null || typeof value !== "object") throw new OptionError(key, "is not a table of fields");
                for (const [k, v] of Object.entries(value)) apply(k, v);
            } else if (key === "surface") {
                if (!has(this.model.surfaces, value)) throw new OptionError("surface", `unknown surface ${JSON.stringify(value)}; choose one of ${Object.keys(this.model.surfaces).join(", ")}`);
                scene.surface = value;
            } else if (has(this.model.parameters, key)) {
                scene[key] = key === "c" ? toNumber("c", value) : checkParameter(this.model.parameters[key], value);
                const fixed = has(this.model.fixed, key) ? this.model.fixed[key] : undefined;
                if (fixed !== undefined && scene[key] !== fixed) {
                    throw new OptionError(key, `this page draws ${key} = ${fixed} only: the surfaces' GLSL is written with it ` +
                                               `(raymarch export-html --${key} ...)`);
                }
            } else if (key === "bounds") {
                scene.bounds = checkBounds(value, this.model.limits);
            } else if (key === "fog" || key === "thickness") {
                const x = toFinite(key, value);
                if (x < 0 || (key === "thickness" && x > 1e6)) throw new OptionError(key, `${x} is outside [0, ${key === "fog" ? "inf)" : "1e6]"}`);
                scene[key] = x;
            } else if (key === "shadows" || key === "transparent" || key === "ground") {
                scene[key] = toBoolean(key, value);
            } else if (key === "outline") {  // drawn by Python's post pass only; kept for the stored command
                const n = toNumber("outline", value);
                if (!Number.isInteger(n) || n < 0 || n > 32) throw new OptionError("outline", `${value} is outside 0..32 pixels`);
                scene.outline = n;
            } else if (key === "ao_radius") {  // Scene's ao_radius: None for a quarter period
                const x = value === null || String(value).trim().toLowerCase() === "none" ? null : toFinite(key, value);
                if (x !== null && !(x > 0 && x <= this.model.limits.bounds)) {
                    throw new OptionError(key, `${x} is outside (0, ${this.model.limits.bounds_text}]`);
                }
                scene.ao_radius = x;
            } else if (key === "texture") {
                const text = value === null ? "none" : String(value);
                if (text.toLowerCase() === "none" || text === "") wanted = null;
                else if (has(this.config.patterns, text)) wanted = text;
                else throw new OptionError("texture", `${JSON.stringify(text)} is not one of this page's patterns (${Object.keys(this.config.patterns).join(", ")})`);
            } else if (key === "texture_kind" || key === "texture_mode" || key === "color_by" || key === "colormap") {
                const choices = { texture_kind: this.model.texture_kinds, texture_mode: this.model.texture_modes, color_by: this.model.color_by,
                                  colormap: this.model.colormaps }[key];
                if (typeof value !== "string" || !choices.includes(value)) throw new OptionError(key, `${JSON.stringify(value)} is not one of ${choices.join(", ")}`);
                scene[key] = value;
            } else if (key === "solid") {
                const text = value === null ? "none" : String(value).trim().toLowerCase();
                if (!["none", "positive", "negative"].includes(text)) throw new OptionError("solid", `${JSON.stringify(value)} is not positive or negative`);
                scene.solid = text === "none" ? null : text;
            } else if (key === "color_range") {
                if (value === null || value === "none" || value === "") { scene.color_range = null; return; }
                const items = typeof value === "string" ? value.split(",") : value;
                if (!Array.isArray(items) || items.length !== 2) throw new OptionError("color_range", `${JSON.stringify(value)} is not LOW,HIGH`);
                const range = items.map((x) => toFinite("color_range", x));
                if (!(range[0] < range[1])) throw new OptionError("color_range", `${range} is not LOW,HIGH with LOW < HIGH`);
                scene.color_range = range;
            } else if (key === "formula") {
                const own = this.model.surfaces.formula ? this.model.surfaces.formula.formula : null;
                if (value !== null && value !== own) throw new OptionError("formula", "this page draws only the formula it was written with (raymarch export-html --formula ...)");
            } else if (key === "colors") {
                const n = toNumber("colors", value);
                if (!Number.isInteger(n) || n < 0 || n > 64) throw new OptionError("colors", `${value} is outside 0..64`);
                scene.colors = n;
            } else if (key === "light") {
                scene.light = checkLight(value);
            } else if (["color_positive", "color_negative", "sky_top", "sky_bottom", "cap_color"].includes(key)) {
                scene[key] = toColor(key, value);
            } else if (key === "background") {
                if (String(value).trim().toLowerCase() === "transparent") scene.transparent = true;
                else { [scene.sky_top, scene.sky_bottom] = toBackground(value); scene.transparent = false; }
            } else if (key === "eye" || key === "target" || key === "up") {
                camera[key] = toVector(key, value, this.model.limits);
            } else if (key === "fov" || key === "far") {
                camera[key] = toFinite(key, value);
            } else if (key === "size") {
                size = parseSize(value);
            } else if (key === "ssaa") {
                const n = toNumber("ssaa", value);
                if (!Number.isInteger(n) || n < 1 || n > this.model.max_ssaa) throw new OptionError("ssaa", `${value} is outside 1..${this.model.max_ssaa}`);
                ssaa = n;
            } else {
                throw new OptionError(key, `unknown option; known: ${OPTIONS.concat(Object.keys(this.model.parameters)).join(", ")}`);
            }
        };
        for (const [key, value] of Object.entries(changes || {})) apply(key, value);
        this._checkScene(scene, given);
        checkCamera(camera);
        const fit = !given.has("size") && this.fitter ? this.fitter.size(ssaa) : null;  // fitting: the size follows ssaa's budget
        if (fit !== null) size = fit;
        checkSamples(size, ssaa, this.model.limits);
        if (this.renderer && (size[0] > this.renderer.maxSize || size[1] > this.renderer.maxSize)) {
            throw new OptionError("size", `${size[0]}x${size[1]} is more than this browser's ${this.renderer.maxSize} pixels per side`);
        }
        scene.texture = this._allowedTexture(scene, wanted);
        this.wantedTexture = wanted;
        this.scene = scene;
        this.camera = camera;
        if (size[0] !== this.size[0] || size[1] !== this.size[1]) {
            this.size = size;
            this.canvas.width = size[0];
            this.canvas.height = size[1];
            this._canvasStyle();
        }
        if (given.has("size") && !fitted && this.fitter) this.fitter.given(size);
        this.ssaa = ssaa;
        this._changed(moving);
        return this.state();
    }

    /** Scene.__post_init__'s checks that a change can break; a new surface takes the level into its range. */
    _checkScene(scene, given) {
        const facts = this.model.surfaces[scene.surface];
        const level = facts.level;
        if (!given.has("c") && given.has("surface")) scene.c = clamp(scene.c, level.low, level.high);
        scene.c = checkParameter(level, scene.c);
        scene.formula = facts.formula;
        if (asSolid(scene) && !facts.solids) {
            if (given.has("thickness") || given.has("solid")) {
                throw new OptionError(given.has("thickness") ? "thickness" : "solid",
                                      `sheets and solids are drawn for ${this._surfacesWhere("solids")}, not ${scene.surface}`);
            }
            scene.thickness = 0.0;  // a new surface without sheets draws the bare surface
            scene.solid = null;
        }
        if (scene.thickness > 0.0 && scene.solid !== null) {
            throw new OptionError("solid", "a sheet (--thickness) is already a solid; give one of --thickness and --solid");
        }
        if (scene.color_by === "true-distance" && !facts.true_distance) {
            if (given.has("color_by")) {
                throw new OptionError("color_by", `true-distance needs a sham with a known true surface (${this._surfacesWhere("true_distance")}), not ${scene.surface}`);
            }
            scene.color_by = "side";
        }
        if (this.model.curvature_colors.includes(scene.color_by) && !facts.curvatures) {
            if (given.has("color_by")) throw new OptionError("color_by", `curvatures are exact for ${this._surfacesWhere("curvatures")}, not ${scene.surface}`);
            scene.color_by = "side";
        }
        if (scene.color_by !== "side" && scene.color_range === null) {
            // raymarch.model.polys.default_color_range for x, y and z; curvatures and distances need sampling in Python.
            if (this.model.curvature_colors.includes(scene.color_by) || scene.color_by === "true-distance") {
                throw new OptionError("color_range", `give LOW,HIGH for --color-by ${scene.color_by} (raymarch export-html finds it)`);
            }
            const half = clipHalfSize(this.model, scene) || (period(this.model, scene) || TAU) / 2.0;
            scene.color_range = [-half, half];
        }
    }

    _surfacesWhere(fact) {
        return Object.keys(this.model.surfaces).filter((name) => this.model.surfaces[name][fact]).join(", ");
    }

    /** The pattern the scene may wear (raymarch.model.nodal.check_tiling): where the fold draws the {4,6} tiling. */
    _allowedTexture(scene, wanted) {
        if (wanted === null || !this.model.surfaces[scene.surface].textured || asSolid(scene)) return null;
        if (scene.surface === "triple-cos" && !(scene.s === 1.0 && scene.h > 0.0 && scene.h < 2.0)) return null;
        if (scene.surface === "schwarz" && !(Math.abs(scene.c) < 1.0)) return null;
        return wanted;
    }

    /** Resolves when the full frame is on the canvas. */
    ready() {
        if (this.failed) return Promise.reject(this.failed);
        if (this.root.dataset.raymarch === "ready") return Promise.resolve(this.state());
        return new Promise((resolve, reject) => this.waiters.push({ resolve, reject }));
    }

    /** Calls listener(state) after every change of scene or camera. Returns a function that removes it. */
    onChange(listener) {
        this.listeners.push(listener);
        return () => { this.listeners = this.listeners.filter((l) => l !== listener); };
    }

    /** The finished frame as a PNG (bytes) with raymarch's metadata, so `raymarch render --from-png` redraws it;
     * extra(pixels, channels) may add to raymarch:render (record.js: a frame's animation record). */
    async screenshotBytes(extra = null) {
        await this.ready();
        const [width, height] = this.size;
        const rgba = this.renderer.pixels(width, height);
        const channels = this.scene.transparent ? 4 : 3;
        let pixels = rgba;
        if (channels === 3) {
            pixels = new Uint8Array(width * height * 3);
            for (let i = 0, j = 0; i < rgba.length; i += 4, j += 3) { pixels[j] = rgba[i]; pixels[j + 1] = rgba[i + 1]; pixels[j + 2] = rgba[i + 2]; }
        }
        const more = extra ? await extra(pixels, channels) : null;
        const text = pngMetadata(this.model, this.config.defaults, this.config.version, this.scene, this.camera, this.size, this.ssaa, this.tracing, this.renderer.name, more);
        return encodePng(width, height, channels, pixels, text);
    }

    /** screenshotBytes as base64 (what a test driver can carry). */
    async screenshot() {
        return bytesBase64(await this.screenshotBytes());
    }

    /** Saves the screenshot as a download named raymarch.png. */
    async download(name = "raymarch.png") {
        const bytes = await this.screenshotBytes();
        const url = URL.createObjectURL(new Blob([bytes], { type: "image/png" }));
        const link = element("a", { href: url, download: name });
        document.body.append(link);
        link.click();
        link.remove();
        setTimeout(() => URL.revokeObjectURL(url), 10000);
    }

    /** Milliseconds of passes full-resolution single-sample passes, each waited for. */
    benchmark(passes = 3) {
        const r = this.renderer;
        const [width, height] = this.size;
        r.ensureTargets(width, height);
        return r.pattern(this.scene.texture).then((pattern) => {
            r.prepare(this.scene, this.tracing, 1);
            const times = [];
            const probe = new Uint8Array(4);
            for (let i = 0; i <= passes; i += 1) {
                const start = performance.now();
                r.draw({ scene: this.scene, camera: this.camera, tracing: this.tracing, size: this.size, output: this.model.outputs.color,
                         viewport: [0, 0, width, height], pattern });
                r.gl.readPixels(0, 0, 1, 1, r.gl.RGBA, r.gl.UNSIGNED_BYTE, probe);
                if (i > 0) times.push(performance.now() - start);  // the first pass warms the program up
            }
            times.sort((a, b) => a - b);
            return { ms: times, median: times[Math.floor(times.length / 2)], size: this.size.slice(), renderer: r.name };
        });
    }

    /** Frees the GL context and the listeners. */
    destroy() {
        this.destroyed = true;
        for (const cleanup of this.cleanups) cleanup();
        this.cleanups = [];
        this.listeners = [];
        this.failed = this.failed || new Error("destroyed");
        if (this.renderer) this.renderer.release();
        this.root.replaceChildren();
    }

    // -- state changes and the frame loop ------------------------------------------------------------

    _changed(moving, succeeded = true) {
        this.version += 1;
        if (moving) this.movingUntil = performance.now() + MOVING_MS;
        if (!this.failed) this._status("drawing");
        const refused = succeeded && Boolean(this.refusal);
        if (refused && this.errorLine) {
            this.refusal = false;
            this.errorLine.textContent = "";
        }
        this._syncPanel(refused);
        const state = this.state();
        for (const listener of this.listeners) {
            try { listener(state); } catch (error) { console.error(error); }
        }
        this._kick();
    }

    _status(value) {
        this.root.dataset.raymarch = value;
        if (value === "ready") {
            const waiters = this.waiters;
            this.waiters = [];
            for (const w of waiters) w.resolve(this.state());
        }
        this._showProgress();
    }

    _fail(error) {
        if (this.destroyed) return;
        this.failed = error;
        this.running = false;
        this.root.dataset.raymarch = "error";
        const missing = error instanceof MissingWebGL2;
        this.message.hidden = false;
        this.message.textContent = missing
            ? "This explorer draws with WebGL2, which this browser does not offer (or has turned off). " +
              "Use a current Firefox, Chrome, Edge or Safari with hardware acceleration on, or draw the picture with `raymarch render`."
            : `The explorer stopped: ${error.message}`;
        if (!missing) console.error(error);
        const waiters = this.waiters;
        this.waiters = [];
        for (const w of waiters) w.reject(error);
    }

    _kick() {
        if (this.running || this.failed) return;
        this.running = true;
        this._loop().catch((error) => this._fail(error));
    }

    async _loop() {
        for (;;) {
            if (this.failed) { this.running = false; return; }
            const version = this.version;
            if (performance.now() < this.movingUntil) {
                await this._preview();
                await nextFrame();
                continue;
            }
            const done = await this._refine(version);
            if (done && version === this.version && performance.now() >= this.movingUntil) {
                this.running = false;
                this.progress = "";
                this._status("ready");
                return;
            }
        }
    }

    /** A whole full-resolution pass of pixels pixels in bands bands, drawn with a program already
     * warm, took seconds: nothing else (previews, passes cut short, a first draw that compiles the
     * program) is measured. "ms a pass" is the median of the last passes. Bands are sized by a
     * pass's work alone: seconds = work + bands x (a band's own cost, waiting for the GPU
     * included), fitted robustly (median slopes) over the last passes, so that more bands, each
     * adding its cost, do not make the next pass's bands smaller still. */
    _measurePass(pixels, bands, seconds) {
        const recent = (this.passTimes || []).filter((m) => m.pixels === pixels).slice(-7);
        recent.push({ pixels, bands, seconds });
        this.passTimes = recent;
        const median = (xs) => { const v = xs.slice().sort((a, b) => a - b), h = v.length >> 1; return v.length % 2 ? v[h] : (v[h - 1] + v[h]) / 2; };
        const slopes = [];
        for (const [i, a] of recent.entries()) {
            for (const b of recent.slice(i + 1)) if (a.bands !== b.bands) slopes.push((a.seconds - b.seconds) / (a.bands - b.bands));
        }
        const typical = median(recent.map((m) => m.seconds));
        const cost = slopes.length ? clamp(median(slopes), 0.0, 0.9 * median(recent.map((m) => m.seconds / m.bands))) : 0.0;
        const work = Math.max(median(recent.map((m) => m.seconds - cost * m.bands)), 0.1 * typical);
        this.passSecondsPerPixel = typical / Math.max(pixels, 1);
        this.workSecondsPerPixel = work / Math.max(pixels, 1);
    }

    _measurePreview(pixels, seconds) {
        const spp = seconds / Math.max(pixels, 1);
        this.previewSecondsPerPixel = this.previewSecondsPerPixel === null ? spp : 0.7 * this.previewSecondsPerPixel + 0.3 * spp;
    }

    /** A quick frame while moving: fewer pixels, stretched over the canvas. */
    async _preview() {
        const r = this.renderer;
        const [width, height] = this.size;
        const scene = this.scene, camera = this.camera;
        const pattern = await r.pattern(scene.texture);
        r.ensureTargets(width, height);
        r.prepare(scene, this.tracing, 1);
        const spp = this.previewSecondsPerPixel ?? this.passSecondsPerPixel ?? 1e-6;
        const k = clamp(Math.ceil(Math.sqrt(width * height * spp / PREVIEW_SECONDS)), 1, 8);
        const w = Math.max(1, Math.ceil(width / k)), h = Math.max(1, Math.ceil(height / k));
        const start = performance.now();
        r.draw({ scene, camera, tracing: this.tracing, size: [w, h], output: this.model.outputs.color,
                 framebuffer: r.targets.preview.framebuffer, viewport: [0, 0, w, h], pattern, ao: this.model.ao_samples.moving });
        r.blit(w, h);
        await r.fence();
        this._measurePreview(w * h, (performance.now() - start) / 1000);
        this.progress = `preview 1/${k}`;
        this._showProgress();
    }

    /** Rows of one band: about BAND_SECONDS of work, and at most MAX_BANDS bands a pass (each
     * costs a round trip to the GPU process). */
    _bandRows(width, height) {
        const fewest = Math.max(1, Math.ceil(height / MAX_BANDS));
        if (this.workSecondsPerPixel === null) return clamp(Math.ceil(height / 4), fewest, height);
        return clamp(Math.floor(BAND_SECONDS / (this.workSecondsPerPixel * width)), fewest, height);
    }

    /** The full frame: N x N passes in bands (top first), each band waited for; false when a change cut it short. */
    async _refine(version) {
        const r = this.renderer;
        const scene = this.scene, camera = this.camera, ssaa = this.ssaa, size = this.size.slice();
        const [width, height] = size;
        const pattern = await r.pattern(scene.texture);
        if (version !== this.version) return false;
        r.ensureTargets(width, height);
        r.prepare(scene, this.tracing, ssaa);
        const samples = ssaa * ssaa;
        // Bands (top first) keep each draw short; a few are in flight at a time, so the GPU does not
        // wait for the page, and a change is noticed within a few bands.
        // A pass is timed from the end of the one before (the GPU has the next pass's bands queued
        // behind it) to the end of its last band; only whole passes with a warm program count.
        const queue = [];
        let bands = 0;
        const start = performance.now();
        let passEnd = start;
        const settle = async () => {
            const { sync, last, warm, count } = queue.shift();
            await r.wait(sync);
            if (!last || version !== this.version) return;
            const now = performance.now();
            if (warm) this._measurePass(width * height, count, (now - passEnd) / 1000);
            passEnd = now;
        };
        const submit = async (last, warm, count) => {
            queue.push({ sync: r.sync(), last, warm, count });
            if (queue.length >= IN_FLIGHT) await settle();
            if (version === this.version) return true;
            r.drop(queue.map((entry) => entry.sync));
            queue.length = 0;
            return false;
        };
        const ao = aoSamples(this.model, ssaa);  // a still's occlusion, shared among its passes
        const pass = async (output, framebuffer, subpixel, blend, aoPass = [0, 1]) => {
            const warm = Boolean(r.raymarchProgram(scene, this.tracing, output).drawn);
            let count = 0;
            for (let top = height; top > 0;) {
                const rows = Math.min(this._bandRows(width, height), top);
                r.draw({ scene, camera, tracing: this.tracing, size, output, subpixel, framebuffer,
                         viewport: [0, top - rows, width, rows], pattern, blend, ao, aoPass });
                bands += 1;
                count += 1;
                top -= rows;
                if (!(await submit(top === 0, warm, count))) return false;
            }
            return true;
        };
        const finish = async () => {
            while (queue.length) await settle();
            if (version !== this.version) return false;
            const pass = this.passSecondsPerPixel === null ? null : this.passSecondsPerPixel * width * height * 1000;
            this.lastFrame = { ms: performance.now() - start, bands, samples, size, pass_ms: pass };
            return true;
        };
        if (ssaa === 1) {
            this.progress = "drawing";
            this._showProgress();
            return (await pass(this.model.outputs.color, null, [0.0, 0.0], null)) && finish();
        }
        r.clearSum();
        const blend = r.sampleBlend(scene.transparent, samples);
        for (let i = 0; i < samples; i += 1) {
            // Renderer.color's grid: offset ((a + 1/2) / N - 1/2, (b + 1/2) / N - 1/2).
            const a = Math.floor(i / ssaa), b = i % ssaa;
            const subpixel = [(a + 0.5) / ssaa - 0.5, (b + 0.5) / ssaa - 0.5];
            if (!(await pass(this.model.outputs.linear, r.targets.sum.framebuffer, subpixel, blend, [i, samples]))) return false;
            r.resolve(i + 1, samples, scene.transparent);  // the mean so far: refinement shows
            this.progress = `sample ${i + 1}/${samples}`;
            this._showProgress();
        }
        return finish();
    }

    // -- the page: canvas and panel ---------------------------------------------------------------

    /** Fixed: the buffer's size in CSS pixels, scaled down (aspect kept) to a narrower box (CSS
     * max-width: 100%); fitting: the box the stylesheet gives it. */
    _canvasStyle() {
        const fit = Boolean(this.fitter && this.fitter.fitting);
        this.canvas.style.width = fit ? "" : `${this.size[0]}px`;
        this.canvas.style.height = fit ? "" : "auto";
    }

    _build() {
        const root = this.root;
        root.classList.add("raymarch-explorer");
        root.dataset.raymarch = "drawing";
        root.replaceChildren();
        this.canvas = element("canvas", { className: "rm-canvas", tabindex: "0", width: String(this.size[0]), height: String(this.size[1]),
                                          "aria-label": "the surface; drag to orbit, right-drag to pan, wheel to zoom, WASD to fly" });
        if (this.standalone) this.canvas.id = "raymarch";
        this._canvasStyle();
        this.message = element("div", { className: "rm-message", role: "alert" });
        this.message.hidden = true;
        const view = element("div", { className: "rm-view" }, [this.canvas, this.message]);
        this.panel = element("div", { className: "rm-panel" });
        root.append(view, this.panel);
        this.controls = {};
        this._buildPanel();
    }

    _row(label, ...controls) {
        const row = element("label", { className: "rm-row" }, [element("span", { className: "rm-label", text: label }), ...controls]);
        return row;
    }

    _select(name, choices, onChange) {
        const select = element("select", { name });
        for (const [value, text] of choices) select.append(element("option", { value, text }));
        select.addEventListener("change", () => this._try(() => onChange(select.value)));
        return select;
    }

    _try(action) {
        try {
            action();
            this.errorLine.textContent = "";
        } catch (error) {
            this._refused(error.message);
        }
    }

    /** Says why a value was refused; the next change that succeeds clears it and puts the current
     * values back in every box, the refused one too. */
    _refused(message) {
        this.errorLine.textContent = message;
        this.refusal = true;
        this._syncPanel();
    }

    _buildPanel() {
        const model = this.model;
        const panel = this.panel;
        const c = this.controls;
        const section = (title) => { const s = element("fieldset", { className: "rm-section" }, [element("legend", { text: title })]); panel.append(s); return s; };

        const surface = section("Surface");
        c.surface = this._select("surface", Object.entries(model.surfaces).map(([name]) => [name, name]), (v) => this.set({ surface: v }));
        surface.append(this._row("surface", c.surface));
        c.title = element("div", { className: "rm-note" });
        surface.append(c.title);
        c.parameters = {};
        for (const name of Object.keys(model.parameters)) {
            const slider = element("input", { type: "range", name });
            const box = element("input", { type: "text", name: `${name}-value`, className: "rm-value", size: "7" });
            const entry = { slider, box, row: this._row(name, slider, box) };
            const fromSlider = () => {
                const spec = this._parameterSpec(name);
                const x = Number(slider.value);
                return spec.allow_infinity && x > spec.ui_high ? "inf" : x;
            };
            slider.addEventListener("input", () => this._try(() => this.set({ [name]: fromSlider() }, { moving: true })));
            slider.addEventListener("change", () => this._try(() => this.set({ [name]: fromSlider() })));
            box.addEventListener("change", () => this._try(() => this.set({ [name]: box.value })));
            c.parameters[name] = entry;
            surface.append(entry.row);
        }
        c.solid = this._select("solid", [["none", "the surface"], ["sheet", "a sheet |f - c| < t"], ["positive", "the solid f > c"],
                                         ["negative", "the solid f < c"]], (v) => {
            if (v === "sheet") this.set({ solid: null, thickness: this.scene.thickness > 0 ? this.scene.thickness : 0.2 });
            else this.set({ solid: v, thickness: 0.0 });
        });
        c.thickness = element("input", { type: "range", name: "thickness", min: "0.001", max: "1", step: "0.001", "aria-label": "half-thickness t of the sheet" });
        c.thicknessBox = element("input", { type: "text", name: "thickness-value", className: "rm-value", size: "7" });
        c.thickness.addEventListener("input", () => this._try(() => this.set({ thickness: Number(c.thickness.value) }, { moving: true })));
        c.thickness.addEventListener("change", () => this._try(() => this.set({ thickness: Number(c.thickness.value) })));
        c.thicknessBox.addEventListener("change", () => this._try(() => this.set({ thickness: c.thicknessBox.value })));
        c.solidRow = this._row("draw", c.solid);
        c.thicknessRow = this._row("thickness", c.thickness, c.thicknessBox);
        surface.append(c.solidRow, c.thicknessRow);
        c.boundsMode = this._select("bounds", [["cell", "one period cell"], ["none", "unbounded lattice"], ["box", "box [-B, B]³"]], (v) => {
            if (v === "box") this.set({ bounds: typeof this.scene.bounds === "number" ? this.scene.bounds : (clipHalfSize(this.model, this.scene) || 2 * this.scene.r) });
            else this.set({ bounds: v });
        });
        c.boundsBox = element("input", { type: "text", name: "bounds-value", className: "rm-value", size: "7", "aria-label": "half-size B of the box" });
        c.boundsBox.addEventListener("change", () => this._try(() => this.set({ bounds: c.boundsBox.value })));
        surface.append(this._row("bounds", c.boundsMode, c.boundsBox));

        const pattern = section("Pattern");
        c.texture = this._select("texture", [["none", "none"], ...Object.entries(this.config.patterns).map(([name, p]) => [name, p.label || name])],
                                 (v) => this.set({ texture: v }));
        c.textureMode = this._select("texture_mode", model.texture_modes.map((m) => [m, m]), (v) => this.set({ texture_mode: v }));
        c.textureKind = this._select("texture_kind", model.texture_kinds.map((m) => [m, m]), (v) => this.set({ texture_kind: v }));
        c.colors = element("input", { type: "number", name: "colors", min: "0", max: "64", step: "1", className: "rm-value" });
        c.colors.addEventListener("change", () => this._try(() => this.set({ colors: Number(c.colors.value) })));
        c.patternNote = element("div", { className: "rm-note" });
        pattern.append(this._row("pattern", c.texture), this._row("mode", c.textureMode), this._row("kind", c.textureKind),
                       this._row("colour classes", c.colors), c.patternNote);

        const light = section("Light");
        c.light = this._select("light", [["camera", "tied to the camera"], ["fixed", "fixed in the world"]], (v) => {
            if (v === "camera") this.set({ light: null });
            else this.set({ light: cameraLight(this.camera) });
        });
        c.lightVector = element("input", { type: "text", name: "light-value", className: "rm-value rm-wide", size: "16", "aria-label": "direction towards the light X,Y,Z" });
        c.lightVector.addEventListener("change", () => this._try(() => this.set({ light: c.lightVector.value })));
        c.shadows = element("input", { type: "checkbox", name: "shadows" });
        c.shadows.addEventListener("change", () => this._try(() => this.set({ shadows: c.shadows.checked })));
        c.fog = element("input", { type: "range", name: "fog", min: "0", max: "0.5", step: "0.001", "aria-label": "fog density" });
        c.fog.addEventListener("input", () => this._try(() => this.set({ fog: Number(c.fog.value) }, { moving: true })));
        c.fog.addEventListener("change", () => this._try(() => this.set({ fog: Number(c.fog.value) })));
        light.append(this._row("key light", c.light), this._row("towards", c.lightVector), this._row("shadows", c.shadows), this._row("fog", c.fog));

        const camera = section("Camera");
        c.fov = element("input", { type: "range", name: "fov", min: "5", max: "120", step: "0.1", "aria-label": "vertical field of view" });
        c.fov.addEventListener("input", () => this._try(() => this.set({ fov: Number(c.fov.value) }, { moving: true })));
        c.fov.addEventListener("change", () => this._try(() => this.set({ fov: Number(c.fov.value) })));
        c.fovValue = element("span", { className: "rm-note" });
        c.eye = element("div", { className: "rm-note rm-vector" });
        const reset = element("button", { type: "button", name: "reset", text: "reset view" });
        reset.addEventListener("click", () => this._try(() => this.set({ camera: this.config.camera })));
        camera.append(this._row("fov", c.fov, c.fovValue), c.eye, reset);

        const output = section("Picture");
        c.screenshot = element("button", { type: "button", name: "screenshot", className: "rm-screenshot", text: "save PNG" });
        if (this.standalone) c.screenshot.id = "screenshot";
        c.screenshot.addEventListener("click", () => this.download().catch((error) => this._refused(error.message)));
        c.progress = element("div", { className: "rm-note rm-progress" });
        c.fullscreen = element("button", { type: "button", name: "fullscreen", className: "rm-fullscreen", text: "fullscreen",
                                           title: "the explorer on the whole screen (key f)" });
        c.fullscreen.addEventListener("click", () => this.toggleFullscreen());
        c.fullscreen.hidden = !document.fullscreenEnabled;
        output.append(c.screenshot, c.fullscreen, recordControl(this, (message) => this._refused(message)));
        if (this.standalone) {  // the page has an address to copy; a notebook's view does not
            c.copyLink = element("button", { type: "button", name: "copy-link", className: "rm-copy-link", text: "copy link" });
            c.copyLink.addEventListener("click", () => this.copyLink());
            c.linkBox = element("input", { type: "text", name: "link", className: "rm-value rm-wide rm-link", readonly: "",
                                           "aria-label": "the link to this view: copy it from here" });
            c.linkBox.hidden = true;
            output.append(c.copyLink, c.linkBox);
        }
        output.append(c.progress);
        this.errorLine = element("div", { className: "rm-error", role: "status" });
        panel.append(this.errorLine, element("div", { className: "rm-help",
            text: "drag: orbit · right-drag or shift-drag: pan · wheel: zoom to the cursor · W A S D, Q E: fly · arrows: look around · shift: faster · " +
                  "two fingers: pinch to zoom, move to pan · f: fullscreen" }));
    }

    /** Enters or leaves fullscreen (the explorer's root: canvas and panel); the canvas fits the screen there. */
    toggleFullscreen() {
        return this.fitter.toggleFullscreen().catch((error) => this._refused(`fullscreen: ${error.message}`));
    }

    /** Copies the link to this view (the page's address with the fragment) to the clipboard; where
     * the clipboard cannot be written (no secure context, no permission), shows it selected in a
     * box beside the button instead. Resolves with the link. */
    async copyLink() {
        const text = this.fragment();
        if (text !== this.written) {
            this.written = text;
            history.replaceState(null, "", `#${text}`);
        }
        const link = location.href;
        const { copyLink: button, linkBox: box } = this.controls;
        try {
            if (!navigator.clipboard || typeof navigator.clipboard.writeText !== "function") throw new Error("no clipboard here");
            await navigator.clipboard.writeText(link);
            box.hidden = true;
            button.textContent = "link copied";
            setTimeout(() => { button.textContent = "copy link"; }, 2000);
        } catch (error) {
            box.hidden = false;
            box.value = link;
            box.title = `the clipboard is not available (${error.message}): copy the link from here`;
            box.focus();
            box.select();
        }
        return link;
    }

    /** A parameter's range on the current surface (the level c has each surface's own). */
    _parameterSpec(name) {
        return name === "c" ? this.model.surfaces[this.scene.surface].level : this.model.parameters[name];
    }

    /** The controls show the current values; one being edited keeps its text unless all is true. */
    _syncPanel(all = false) {
        if (!this.controls || !this.controls.surface) return;
        const c = this.controls, s = this.scene, model = this.model;
        const fam = model.surfaces[s.surface];
        const put = (input, value) => { if (all || document.activeElement !== input) input.value = value; };
        put(c.surface, s.surface);
        c.title.textContent = fam.title;
        for (const [name, entry] of Object.entries(c.parameters)) {
            const spec = this._parameterSpec(name);
            entry.row.hidden = !fam.parameters.includes(name);
            entry.row.title = `${spec.meaning}, in ${describeRange(spec)}`;
            const top = spec.allow_infinity ? spec.ui_high + spec.step : spec.ui_high;
            entry.slider.min = String(spec.ui_low);
            entry.slider.max = String(top);
            entry.slider.step = String(spec.step);
            entry.slider.setAttribute("aria-label", spec.meaning);
            const fixed = (model.fixed || {})[name] !== undefined;
            entry.slider.disabled = entry.box.disabled = fixed;
            if (fixed) entry.row.title += "; fixed when the page was written";
            const value = real(s[name]);
            put(entry.slider, String(value === Infinity ? top : value));
            put(entry.box, value === Infinity ? "inf" : pyRepr(value));
        }
        c.solidRow.hidden = !fam.solids;
        c.thicknessRow.hidden = !(fam.solids && s.thickness > 0);
        put(c.solid, s.thickness > 0 ? "sheet" : s.solid === null ? "none" : s.solid);
        put(c.thickness, String(s.thickness));
        put(c.thicknessBox, pyRepr(s.thickness));
        put(c.boundsMode, s.bounds === null ? "none" : s.bounds === "cell" ? "cell" : "box");
        c.boundsBox.hidden = typeof s.bounds !== "number";
        if (typeof s.bounds === "number") put(c.boundsBox, pyRepr(s.bounds));
        put(c.textureMode, s.texture_mode);
        put(c.textureKind, s.texture_kind);
        put(c.colors, String(s.colors));
        const wearable = this._allowedTexture(s, "probe") !== null;
        put(c.texture, this.wantedTexture === null ? "none" : this.wantedTexture);
        c.patternNote.textContent = wearable || this.wantedTexture === null ? "" :
            `not drawn here: patterns follow the {4,6} tiling of ${this._surfacesWhere("textured")} as bare surfaces ` +
            "(schwarz for |c| < 1, triple-cos at s = 1 with 0 < h < 2)";
        put(c.light, s.light === null ? "camera" : "fixed");
        c.lightVector.disabled = s.light === null;
        put(c.lightVector, (s.light === null ? cameraLight(this.camera) : s.light).map((x) => x.toFixed(4)).join(","));
        c.shadows.checked = s.shadows;
        put(c.fog, String(s.fog));
        put(c.fov, String(this.camera.fov));
        c.fovValue.textContent = `${this.camera.fov.toFixed(1)}°`;
        const v = (x) => x.map((y) => y.toFixed(3)).join(", ");
        c.eye.textContent = `eye ${v(this.camera.eye)} · target ${v(this.camera.target)}`;
    }

    _showProgress() {
        if (!this.controls || !this.controls.progress) return;
        const status = this.root.dataset.raymarch;
        const spp = this.passSecondsPerPixel;
        const timing = spp === null ? "" : ` · ${(spp * this.size[0] * this.size[1] * 1000).toFixed(0)} ms a pass`;
        const text = status === "ready" ? `${this.size[0]}×${this.size[1]}, ${this.ssaa}×${this.ssaa} samples${timing}` : `${this.progress || "drawing"}${timing}`;
        this.controls.progress.textContent = text;
    }

    // -- mouse, wheel and keys -------------------------------------------------------------------

    _listen(target, type, handler, options) {
        target.addEventListener(type, handler, options);
        this.cleanups.push(() => target.removeEventListener(type, handler, options));
    }

    /** Canvas pixels (drawing buffer) per CSS pixel. */
    _pixelScale() {
        const rect = this.canvas.getBoundingClientRect();
        return rect.width > 0 ? this.size[0] / rect.width : 1;
    }

    orbit(dx, dy) {
        const c = this.camera;
        const up = normalize(c.up);
        let offset = rotate(sub(c.eye, c.target), up, -dx * 0.008);
        const angle = Math.acos(clamp(dot(normalize(offset), up), -1, 1));
        const wanted = clamp(angle - dy * 0.008, 0.02, Math.PI - 0.02);
        const axis = cross(up, offset);
        if (norm(axis) > 0) offset = rotate(offset, normalize(axis), wanted - angle);
        return { eye: add(c.target, offset) };
    }

    pan(dx, dy) {
        const c = this.camera;
        const [, right, up] = basis(c);
        const perPixel = 2.0 * norm(sub(c.target, c.eye)) * tanHalfFov(c) / this.size[1];
        const move = add(scale(right, -dx * perPixel), scale(up, dy * perPixel));
        return { eye: add(c.eye, move), target: add(c.target, move) };
    }

    /** Zoom by factor (below 1: closer) about the point under canvas pixel (x, y), y from the top. */
    zoom(factor, x, y) {
        const c = this.camera;
        const [forward, right, up] = basis(c);
        const [width, height] = this.size;
        const tan = tanHalfFov(c);
        const film = [(2.0 * x / width - 1.0) * tan * width / height, (1.0 - 2.0 * y / height) * tan];
        const ray = normalize(add(forward, add(scale(right, film[0]), scale(up, film[1]))));
        const pivot = add(c.eye, scale(ray, norm(sub(c.target, c.eye)) / dot(ray, forward)));
        const toward = (p) => add(pivot, scale(sub(p, pivot), factor));
        return { eye: toward(c.eye), target: toward(c.target) };
    }

    _move(changes) {
        try { this.set(changes, { moving: true }); } catch (error) { /* a degenerate step is skipped */ }
    }

    _bindInput() {
        const canvas = this.canvas;
        this._listen(canvas, "contextmenu", (event) => event.preventDefault());
        bindGestures(this, canvas);
        this._listen(canvas, "wheel", (event) => {
            event.preventDefault();
            const lines = event.deltaMode === 1 ? 16 : event.deltaMode === 2 ? 400 : 1;
            const factor = clamp(Math.exp(event.deltaY * lines * 0.0015), 0.5, 2.0);
            const rect = canvas.getBoundingClientRect();
            const k = this._pixelScale();
            this._move(this.zoom(factor, (event.clientX - rect.left) * k, (event.clientY - rect.top) * k));
        }, { passive: false });
        const keyTarget = this.standalone ? window : canvas;
        const typing = (event) => event.target instanceof HTMLInputElement || event.target instanceof HTMLSelectElement || event.target instanceof HTMLTextAreaElement;
        // Every change of the held keys or of Shift first flies the time up to it with the keys held
        // until then, so the distance is the speed times the time held, whatever the frame rate.
        const shift = (event) => {
            if (event.shiftKey === this.fast) return;
            this._flyTo(performance.now());
            this.fast = event.shiftKey;
        };
        this._listen(keyTarget, "keydown", (event) => {
            if (typing(event) || event.ctrlKey || event.metaKey || event.altKey) return;
            shift(event);
            const key = event.key.length === 1 ? event.key.toLowerCase() : event.key;
            if (key === "f" && !event.repeat) {
                event.preventDefault();
                this.toggleFullscreen();
                return;
            }
            if (!FLY_KEYS.has(key)) return;
            event.preventDefault();
            if (!this.keys.has(key)) {
                this._flyTo(performance.now());
                this.keys.add(key);
                if (!this.flying) this._fly();
            }
        });
        this._listen(keyTarget, "keyup", (event) => {
            shift(event);
            const key = event.key.length === 1 ? event.key.toLowerCase() : event.key;
            if (!this.keys.has(key)) return;
            this._flyTo(performance.now());
            this.keys.delete(key);
        });
        this._listen(window, "blur", () => this.keys.clear());
        this._listen(document, "visibilitychange", () => { if (document.hidden) this.keys.clear(); });
    }

    /** Flies while keys are held, a step each frame: W A S D Q E move the eye and target, arrows turn the view. */
    _fly() {
        this.flying = true;
        this.flyLast = performance.now();
        const step = () => {
            if (this.keys.size === 0 || this.failed || this.destroyed) { this.flying = false; return; }
            this._flyTo(performance.now());
            requestAnimationFrame(step);
        };
        requestAnimationFrame(step);
    }

    /** Moves the view as the held keys do from the last step to now (performance.now()'s
     * milliseconds): 2 feature sizes a second, Shift 4 times that, turning 1.2 radians a second.
     * Only a gap over MAX_FLY_STEP (a stalled page) counts as that much. */
    _flyTo(now) {
        const elapsed = (now - this.flyLast) / 1000;
        if (!(elapsed > 0)) return;
        this.flyLast = now;
        if (this.keys.size === 0 || this.failed) return;
        const dt = Math.min(elapsed, MAX_FLY_STEP);
        const c = this.camera;
        const [forward, right, up] = basis(c);
        const feature = featureScale(this.model, this.scene);
        const speed = 2.0 * feature * dt * (this.fast ? 4.0 : 1.0);
        const has = (k) => this.keys.has(k);
        let move = [0, 0, 0];
        if (has("w")) move = add(move, forward);
        if (has("s")) move = sub(move, forward);
        if (has("d")) move = add(move, right);
        if (has("a")) move = sub(move, right);
        if (has("e")) move = add(move, up);
        if (has("q")) move = sub(move, up);
        let eye = add(c.eye, scale(move, speed));
        let view = sub(c.target, c.eye);
        const turn = 1.2 * dt;
        const worldUp = normalize(c.up);
        if (has("ArrowLeft")) view = rotate(view, worldUp, turn);
        if (has("ArrowRight")) view = rotate(view, worldUp, -turn);
        if (has("ArrowUp") || has("ArrowDown")) {
            const angle = Math.acos(clamp(dot(normalize(view), worldUp), -1, 1));
            const wanted = clamp(angle + (has("ArrowUp") ? -turn : turn), 0.02, Math.PI - 0.02);
            view = rotate(view, normalize(cross(worldUp, view)), wanted - angle);
        }
        this._move({ eye, target: add(eye, view) });
    }

    // -- the URL fragment (standalone page) --------------------------------------------------------

    /** The view as a URL fragment: render's option names, values that read back exactly. */
    fragment() {
        const s = this.scene, c = this.camera;
        const num = (x) => pyRepr(real(x));
        const vec = (v) => v.map(pyRepr).join(",");
        const items = [["surface", s.surface]];
        for (const name of Object.keys(this.model.parameters)) items.push([name, num(s[name])]);
        items.push(["bounds", s.bounds === null ? "none" : typeof s.bounds === "number" ? pyRepr(s.bounds) : s.bounds],
                   ["thickness", pyRepr(s.thickness)], ["solid", s.solid === null ? "none" : s.solid], ["color_by", s.color_by],
                   ["color_range", s.color_range === null ? "none" : vec(s.color_range)], ["colormap", s.colormap],
                   ["eye", vec(c.eye)], ["target", vec(c.target)], ["up", vec(c.up)], ["fov", pyRepr(c.fov)], ["far", pyRepr(c.far)],
                   ["texture", s.texture === null ? "none" : s.texture], ["texture_kind", s.texture_kind], ["texture_mode", s.texture_mode],
                   ["colors", String(s.colors)], ["light", s.light === null ? "camera" : vec(s.light)], ["fog", pyRepr(s.fog)],
                   ["shadows", String(s.shadows)], ["color_positive", vec(s.color_positive)], ["color_negative", vec(s.color_negative)],
                   ["sky_top", vec(s.sky_top)], ["sky_bottom", vec(s.sky_bottom)], ["cap_color", vec(s.cap_color)],
                   ["transparent", String(s.transparent)], ["ssaa", String(this.ssaa)]);
        if (!(this.fitter && this.fitter.fitting)) items.push(["size", `${this.size[0]}x${this.size[1]}`]);  // fitting: the window's
        return items.map(([k, v]) => `${k}=${encodeURIComponent(v).replace(/%2C/g, ",")}`).join("&");
    }

    /** Apply a fragment fragment() wrote (or one typed by hand); unknown names are skipped. */
    applyFragment(text) {
        const params = new URLSearchParams(text.replace(/^#/, ""));
        const changes = {};
        const known = new Set([...Object.keys(this.model.parameters), ...SCENE_OPTIONS, ...CAMERA_OPTIONS, "background", "ssaa", "size"]);
        known.delete("formula");
        for (const [key, value] of params) {
            if (known.has(key.replace(/-/g, "_"))) changes[key] = value;
        }
        if (Object.keys(changes).length) this.set(changes);
    }

    _bindFragment() {
        if (location.hash.length > 1) {
            try { this.applyFragment(location.hash); } catch (error) { this._refused(`link: ${error.message}`); }
        }
        this.written = location.hash.replace(/^#/, "");
        let timer = null;
        this.onChange(() => {
            clearTimeout(timer);
            timer = setTimeout(() => {
                const text = this.fragment();
                if (text !== this.written) {
                    this.written = text;
                    history.replaceState(null, "", `#${text}`);
                }
                if (this.controls.linkBox && !this.controls.linkBox.hidden) this.controls.linkBox.value = location.href;
            }, 150);
        });
        this._listen(window, "hashchange", () => {
            const text = location.hash.replace(/^#/, "");
            if (text === this.written) return;
            this.written = text;
            try { this.applyFragment(text); } catch (error) { this._refused(`link: ${error.message}`); }
        });
    }
}

/** The longest time one fly step integrates (seconds): only a gap such as a stalled page is cut. */
const MAX_FLY_STEP = 1.0;
const FLY_KEYS = new Set(["w", "a", "s", "d", "q", "e", "ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown"]);

/** The explorer in root; in the standalone page also window.raymarch. */
export function createExplorer(root, config, options = {}) {
    const explorer = new Explorer(root, config, options);
    if (options.standalone) {
        window.raymarch = {
            explorer,
            set: (changes) => explorer.set(changes),
            state: () => explorer.state(),
            settings: () => explorer.settings(),
            ready: () => explorer.ready(),
            screenshot: () => explorer.screenshot(),
            recordFrames: async (options) => (await recordFrames(explorer, options)).map(bytesBase64),
            recordDownload: (options) => recordDownload(explorer, options),
            download: (name) => explorer.download(name),
            fragment: () => explorer.fragment(),
            copyLink: () => explorer.copyLink(),
            fullscreen: () => explorer.toggleFullscreen(),
            benchmark: (passes) => explorer.benchmark(passes),
            frameUniforms: (scene, camera, size, tracing, output) => frameUniforms(config.model, scene, camera, size, tracing, output),
            withDefines,
            pyRepr,
            pyJson: (value, ints = []) => pyJson(value, new Set(ints)),
            reproduceCommand: (scene, camera, size, ssaa, tracing) => reproduceCommand(config.model, config.defaults, scene, camera, size, ssaa, tracing),
            pngMetadata: (scene, camera, size, ssaa, tracing, renderer) => pngMetadata(config.model, config.defaults, config.version, scene, camera, size, ssaa, tracing, renderer),
            selfCheck: () => selfCheck(config),
            // The port of raymarch's Python, with the model tables passed in (tests/test_web.py).
            lib: { frameUniforms, variant, withDefines, prelude, period, pyRepr, pyJson, reproduceCommand, pngMetadata, fitSize, sweepValue,
                   zipStored: (files) => bytesBase64(zipStored(files.map((f) => ({ name: f.name, bytes: base64Bytes(f.bytes) })))) },
        };
    }
    return explorer;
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

// ---- anywidget: raymarch.web.widget.Explorer ------------------------------------------------------

/** action at most once every ms, last with the latest state (leading calls wait ms). */
function throttle(action, ms) {
    let timer = null;
    return () => {
        if (timer === null) timer = setTimeout(() => { timer = null; action(); }, ms);
    };
}

export default {
    render({ model, el }) {
        const root = document.createElement("div");
        el.append(root);
        const config = { ...model.get("_config"), scene: model.get("scene"), camera: model.get("camera"),
                         size: model.get("size"), ssaa: model.get("ssaa") };
        const explorer = createExplorer(root, config, { standalone: false });
        let pulling = false;
        const push = throttle(() => {
            if (explorer.destroyed) return;
            const state = explorer.state();
            model.set("scene", state.scene);
            model.set("camera", state.camera);
            model.save_changes();
        }, 100);
        explorer.onChange(() => { if (!pulling) push(); });
        // Once the view settles, its finished frame (a PNG with raymarch's metadata) goes to the
        // kernel, which shows it beside the widget in the output: what viewers without a kernel see.
        const limit = Number(model.get("_config").picture_pixels) || 0;
        let sent = null;
        const sendPicture = async () => {
            try {
                await explorer.ready();
                const version = explorer.version;
                if (version === sent || explorer.destroyed || explorer.size[0] * explorer.size[1] > limit) return;
                sent = version;
                const bytes = await explorer.screenshotBytes();
                if (version === explorer.version && !explorer.destroyed) model.send({ type: "picture" }, undefined, [bytes.buffer]);
            } catch (error) { /* no frame or no kernel to hear of it: the output keeps its picture */ }
        };
        explorer.onChange(sendPicture);
        sendPicture();
        const pull = () => {
            pulling = true;
            try {
                explorer.set({ scene: model.get("scene"), camera: model.get("camera"), size: model.get("size"), ssaa: model.get("ssaa") });
            } catch (error) {
                console.error(error);
            } finally {
                pulling = false;
            }
        };
        const events = ["change:scene", "change:camera", "change:size", "change:ssaa"];
        for (const event of events) model.on(event, pull);
        el.raymarch = explorer;
        return () => {
            for (const event of events) model.off(event, pull);
            explorer.destroy();
        };
    },
};
