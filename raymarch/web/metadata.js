// raymarch's explorer: the text and PNGs Python writes: float repr, json.dumps(sort_keys=True),
// shlex.quote, the reproducing command, raymarch's PNG text chunks, and base64.

import { declaration, declared, isRead, sameValue } from "./declared.js";
import { crc32 } from "./record.js";
import { has, real } from "./vec.js";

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

export function pyString(text) {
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

/** raymarch.model.declare._spell: a declared field's option and value, by the way its kind is written. */
function spellOption(option, kind, value) {
    if (kind === "bool") return value ? option : `--no-${option.slice(2)}`;
    if (kind === "color" || kind === "vector" || kind === "pair" || kind === "box") return `${option}=${value.map(pyRepr).join(",")}`;
    if (kind === "real") return `${option} ${pyRepr(real(value))}`;
    if (kind === "text" || kind === "texture") return `${option} ${shellQuote(String(value))}`;
    return `${option} ${value}`;
}

/** The fields stored as they are spelled themselves ("own"): the scene's surface parameters where its
 * surface reads them, the clip bounds (none with a box) and the sky (raymarch.model.scene._parameter, _spell_bounds,
 * _spell_background). Any other "own" field (the sky's bottom, transparency) is spelled by one of these. */
const OWN_SPELLING = {
    parameter: (model, scene, param) => (model.surfaces[scene.surface].parameters.includes(param.name)
        ? [`${param.option} ${pyRepr(real(scene[param.name]))}`] : []),
    bounds: (model, scene, param) => {
        if (scene.box !== null && scene.box !== undefined) return [];  // the box replaces the cube (--box)
        return [`${param.option} ${scene.bounds === null ? "none" : typeof scene.bounds === "number" ? pyRepr(scene.bounds) : scene.bounds}`];
    },
    sky_top: (model, scene, param) => {
        const vec = (v) => v.map(pyRepr).join(",");
        const bottom = declaration(model, "scene", "sky_bottom");
        if (scene.transparent) return [`${param.option} transparent`];
        if (sameValue(scene.sky_top, scene.sky_bottom) && !sameValue(scene.sky_top, param.default)) return [`${param.option}=${vec(scene.sky_top)}`];
        if (!sameValue(scene.sky_top, param.default) || !sameValue(scene.sky_bottom, bottom.default)) {
            return [`${param.option}=${vec(scene.sky_top)},${vec(scene.sky_bottom)}`];
        }
        return [];
    },
};

/** raymarch.model.declare.stored_options: the options that set owner's declared fields, in their
 * order: those stored always, and those changed from the default that the values read. */
export function storedOptions(model, owner, values) {
    const parts = [];
    for (const param of declared(model, owner)) {
        const value = values[param.name];
        if (param.store === "own") {
            const spell = has(model.parameters, param.name) ? OWN_SPELLING.parameter : has(OWN_SPELLING, param.name) ? OWN_SPELLING[param.name] : null;
            if (spell !== null) parts.push(...spell(model, values, param));
            continue;
        }
        if (value === null || value === undefined) continue;
        if (param.store === "changed" && sameValue(value, param.default)) continue;
        if (!isRead(param, values)) continue;
        parts.push(spellOption(param.option, param.kind, value));
    }
    return parts;
}

/** raymarch.io.metadata.reproduce_command: a `raymarch render` line that draws the picture again
 * (defaults holds the default tracing). */
export function reproduceCommand(model, defaults, scene, camera, size, ssaa = 1, tracing = null) {
    const parts = ["raymarch", "render", ...storedOptions(model, "scene", scene), ...storedOptions(model, "camera", camera),
                   `--size ${size[0]}x${size[1]}`];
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

export function base64Bytes(text) {
    const binary = atob(text);
    const out = new Uint8Array(binary.length);
    for (let i = 0; i < binary.length; i += 1) out[i] = binary.charCodeAt(i);
    return out;
}

export function bytesBase64(bytes) {
    let binary = "";
    for (let i = 0; i < bytes.length; i += 0x8000) binary += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
    return btoa(binary);
}

