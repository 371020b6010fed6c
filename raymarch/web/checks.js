// raymarch's explorer: the values of render's options, read and checked as Python checks them
// (raymarch.cli.options, raymarch.model), refused with Python's words.

import { pyRepr } from "./metadata.js";
import { inRangeOfSquares } from "./model.js";
import { cross, norm, sub } from "./vec.js";

export class OptionError extends Error {
    constructor(option, detail) {
        super(`--${option.replace(/_/g, "-")}: ${detail}`);
        this.option = option;
    }
}

export function toNumber(option, value) {
    if (typeof value === "number") return value;
    if (typeof value === "string") {
        const text = value.trim().toLowerCase();
        if (text === "inf" || text === "infinity" || text === "+inf") return Infinity;
        if (text !== "" && !Number.isNaN(Number(text))) return Number(text);
    }
    throw new OptionError(option, `${JSON.stringify(value)} is not a number`);
}

export function toFinite(option, value) {
    const x = toNumber(option, value);
    if (!Number.isFinite(x)) throw new OptionError(option, `${x} must be a finite number`);
    return x;
}

export function toVector(option, value, limits = null) {
    const items = typeof value === "string" ? value.split(",") : value;
    if (!Array.isArray(items) || items.length !== 3) throw new OptionError(option, `${JSON.stringify(value)} is not X,Y,Z`);
    const vector = items.map((x) => toFinite(option, x));
    if (limits !== null && !vector.every((x) => Math.abs(x) <= limits.coordinate)) {
        throw new OptionError(option, `${vector.join(",")}: each component must be within ±${limits.coordinate_text}`);
    }
    return vector;
}

export function toColor(option, value) {
    if (typeof value === "string" && /^#[0-9a-fA-F]{6}$/.test(value.trim())) {
        const hex = value.trim();
        return [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16) / 255.0);
    }
    const rgb = toVector(option, value);
    if (!rgb.every((x) => x >= 0.0 && x <= 1.0)) throw new OptionError(option, `${rgb} must be three numbers in [0, 1]`);
    return rgb;
}

/** raymarch.cli.options.parse_background: one colour, or the sky's top and bottom (#rrggbb,#rrggbb or six numbers). */
export function toBackground(value) {
    const parts = typeof value === "string" ? value.split(",") : Array.isArray(value) ? value : null;
    if (parts !== null && parts.length === 2) return [toColor("background", parts[0]), toColor("background", parts[1])];
    if (parts !== null && parts.length === 6) return [toColor("background", parts.slice(0, 3)), toColor("background", parts.slice(3))];
    const color = toColor("background", value);
    return [color, color.slice()];
}

// ---- a declared field, checked by its spec (raymarch.model.specs, raymarch.model.declare.check_value) ----

/** raymarch.model.specs.show: a value as a file spells it (JSON, floats as repr), cut to 40 characters. */
export function showValue(value) {
    let text;
    if (typeof value === "number") text = Number.isInteger(value) && Math.abs(value) < 1e16 ? String(value) : pyRepr(value);
    else if (Array.isArray(value)) text = `[${value.map(showValue).join(", ")}]`;
    else {
        try { text = JSON.stringify(value) ?? String(value); } catch (error) { text = typeof value; }
    }
    return text.length <= 40 ? text : `${text.slice(0, 37)}...`;
}

const bound = (x) => (x === "inf" ? Infinity : x === "-inf" ? -Infinity : x);

/** Spec.description: what a value of the spec may be (Optional adds "or null"). */
export function describeSpec(spec) {
    const unbounded = bound(spec.low) === -Infinity && bound(spec.high) === Infinity && !spec.infinity;
    const text = {
        number: () => (unbounded ? "a finite number" : `a number in ${spec.range}`),
        integer: () => `a whole number in ${spec.low}..${spec.high}`,
        boolean: () => "true or false",
        choice: () => `one of ${spec.words.join(", ")}`,
        text: () => `${spec.path ? "a path" : "a string"} of at most ${spec.limit} characters`,
        vector: () => `${spec.length} numbers`,
        bounds: () => "a number in (0, inf), 'cell' or 'none'",
    }[spec.type];
    return `${text ? text() : "a value"}${spec.optional ? " or null" : ""}`;
}

/** A number a spec takes as an option does: a number, or text that reads as one (inf too). */
function readNumber(value) {
    if (typeof value === "number") return value;
    if (typeof value === "string") {
        const text = value.trim().toLowerCase();
        if (["inf", "infinity", "+inf"].includes(text)) return Infinity;
        if (["-inf", "-infinity"].includes(text)) return -Infinity;
        if (text !== "" && !Number.isNaN(Number(text))) return Number(text);
    }
    return null;
}

/** A number checked by a number spec: Number.check's and Integer.check's refusals, with Python's words. */
function checkNumber(option, spec, value, whole) {
    const x = readNumber(value);
    const shown = x === null ? showValue(value) : whole ? String(x) : pyRepr(x);  // a real is a float, as the option reads it
    const fail = () => new OptionError(option, `${shown} is not ${describeSpec(spec)}`);
    if (x === null || Number.isNaN(x) || (whole && !Number.isInteger(x))) throw fail();
    if (!Number.isFinite(x) && !(spec.infinity && x > 0)) throw fail();
    const low = bound(spec.low), high = bound(spec.high);
    const tooLow = spec.low_open ? x <= low : x < low;
    const tooHigh = whole ? x > high : spec.high_open ? x >= high : x > high;
    if (tooLow || tooHigh) throw new OptionError(option, `${shown} is outside ${whole ? `${spec.low}..${spec.high}` : spec.range}`);
    return x;
}

/** A declared field's value as an option gives it (text, or the value itself), checked by the field's spec
 * as raymarch.model.declare.check_value does, refused with its words: "outline: 40 is outside 0..32". */
export function checkDeclared(param, value) {
    const option = param.option.replace(/^--/, "");
    const spec = param.spec;
    if (spec.optional && (value === null || value === undefined || (typeof value === "string" && ["none", ""].includes(value.trim().toLowerCase())))) {
        return null;
    }
    const fail = () => new OptionError(option, `${showValue(value)} is not ${describeSpec(spec)}`);
    if (spec.type === "number" || spec.type === "integer") return checkNumber(option, spec, value, spec.type === "integer");
    if (spec.type === "boolean") {
        if (typeof value === "boolean") return value;
        const text = typeof value === "string" ? value.trim().toLowerCase() : null;
        if (["1", "true", "yes", "on"].includes(text)) return true;
        if (["0", "false", "no", "off"].includes(text)) return false;
        throw fail();
    }
    if (spec.type === "choice") {
        if (typeof value !== "string" || !spec.words.includes(value)) throw fail();
        return value;
    }
    if (spec.type === "text") {
        if (typeof value !== "string" || value.length > spec.limit || (spec.path && (value.includes("\0") || !value))) throw fail();
        return value;
    }
    if (spec.type === "vector") {
        const items = typeof value === "string" ? value.split(",") : value;
        if (!Array.isArray(items) || items.length !== spec.length) throw fail();
        const vector = items.map((x) => checkNumber(option, spec.item, x, spec.item.type === "integer"));
        if (spec.nonzero && vector.every((x) => x === 0)) throw new OptionError(option, `${showValue(vector)} is all zero`);
        return vector;
    }
    throw fail();
}

export function describeRange(parameter) {
    const low = `${parameter.low_open ? "(" : "["}${parameter.low}`;
    const high = parameter.allow_infinity ? "inf]" : parameter.high === null ? "inf)" : `${parameter.high}]`;
    return `${low}, ${high}`;
}

/** Parameter.check: a value in the parameter's range, infinity only where it is allowed. */
export function checkParameter(parameter, value) {
    const x = toNumber(parameter.name, value);
    if (Number.isNaN(x) || (x === Infinity && !parameter.allow_infinity) || x === -Infinity) {
        throw new OptionError(parameter.name, `${x} is not allowed; ${parameter.meaning} must be in ${describeRange(parameter)}`);
    }
    const high = parameter.high === null ? Infinity : parameter.high;
    const tooLow = parameter.low_open ? x <= parameter.low : x < parameter.low;
    if (tooLow || x > high) throw new OptionError(parameter.name, `${x} is outside ${describeRange(parameter)} (the ${parameter.meaning})`);
    return x === Infinity ? "inf" : x;
}

export function checkBounds(value, limits) {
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

/** repr(text) of a Python str, for the command line's refusals. */
function pyStr(text) {
    const quote = text.includes("'") && !text.includes('"') ? '"' : "'";
    const body = text.replace(/\\/g, "\\\\").replace(/\n/g, "\\n").replace(/\r/g, "\\r").replace(/\t/g, "\\t");
    return quote + (quote === "'" ? body.replace(/'/g, "\\'") : body) + quote;
}

/** raymarch.model.values.parse_number: decimals, pi, and products and quotients of them (2pi, -3pi/4); null for anything else. */
export function parseOptionNumber(text) {
    let t = String(text).trim().toLowerCase().replace(/π/g, "pi").replace(/ /g, "");
    let sign = 1.0;
    if (t !== "" && "+-".includes(t[0])) { sign = t[0] === "-" ? -1.0 : 1.0; t = t.slice(1); }
    const factor = /(\d+\.?\d*(?:e[-+]?\d+)?|\.\d+(?:e[-+]?\d+)?|pi)/y;
    let value = null, position = 0, operator = "*";
    while (position < t.length) {
        factor.lastIndex = position;
        const match = factor.exec(t);
        if (!match) break;
        const x = match[1] === "pi" ? Math.PI : parseFloat(match[1]);
        value = value === null ? x : operator === "*" ? value * x : x ? value / x : Infinity;
        position = factor.lastIndex;
        operator = "*";
        if (position < t.length && "*/".includes(t[position])) {
            operator = t[position];
            position += 1;
            if (position === t.length) { value = null; break; }
        }
    }
    if (value === null || position !== t.length || t === "") return null;
    value *= sign;
    return Number.isFinite(value) ? value : null;
}

/** raymarch.cli.options.parse_box for text, then raymarch.model.scene._check_box: six finite numbers, low below high. */
export function checkBox(value, limits) {
    if (value === null || value === undefined || (typeof value === "string" && ["none", ""].includes(value.trim().toLowerCase()))) return null;
    let corners = value;
    if (typeof value === "string") {
        corners = value.split(",").map(parseOptionNumber);
        if (corners.includes(null)) throw new OptionError("box", `${pyStr(value)} is not X0,Y0,Z0,X1,Y1,Z1 (six numbers, which may use pi)`);
        if (corners.length !== 6) throw new OptionError("box", `${pyStr(value)} must have six numbers X0,Y0,Z0,X1,Y1,Z1`);
    }
    const numbers = Array.isArray(corners) && corners.length <= 16 && corners.every((x) => typeof x === "number");
    let shown = numbers ? `(${corners.map(pyRepr).join(", ")})` : showValue(value);  // a tuple of floats, as the option reads it
    if (shown.length > 60) shown = `${shown.slice(0, 57)}...`;
    if (!numbers || corners.length !== 6 || !corners.every(Number.isFinite)) {
        throw new OptionError("box", `${shown} is not six finite numbers X0,Y0,Z0,X1,Y1,Z1`);
    }
    if (!corners.every((x) => Math.abs(x) <= limits.bounds)) {
        throw new OptionError("box", `${shown}: each corner coordinate must be within +-${limits.bounds_text}`);
    }
    if (![0, 1, 2].every((i) => corners[i] < corners[i + 3])) {
        throw new OptionError("box", `${shown} is empty: each low corner coordinate must be below its high one (x0 < x1, y0 < y1, z0 < z1)`);
    }
    return corners.slice();
}

export function checkLight(value) {
    if (value === null || value === undefined) return null;
    if (typeof value === "string" && ["camera", "none", ""].includes(value.trim().toLowerCase())) return null;
    const xyz = inRangeOfSquares(toVector("light", value));  // raymarch.model.scene._check_light
    const n = Math.sqrt(xyz[0] * xyz[0] + xyz[1] * xyz[1] + xyz[2] * xyz[2]);
    if (!(n > 0.0) || !Number.isFinite(n)) throw new OptionError("light", `${xyz} has no direction`);
    if (Math.abs(n - 1.0) <= 4.0 * Number.EPSILON) return xyz;  // a unit vector stays itself (Python's UNIT_SLACK)
    return [xyz[0] / n, xyz[1] / n, xyz[2] / n];
}

export function checkCamera(camera) {
    if (!(camera.fov > 0.0 && camera.fov < 180.0)) throw new OptionError("fov", `${camera.fov} is outside (0, 180) degrees`);
    if (!(camera.far > 0.0 && Number.isFinite(camera.far))) throw new OptionError("far", `${camera.far} is outside (0, inf)`);
    const forward = sub(camera.target, camera.eye);
    if (norm(forward) === 0.0) throw new OptionError("eye", "eye equals target; the camera needs a direction to look in");
    const up = inRangeOfSquares(camera.up);
    if (norm(cross(forward, up)) <= 1e-9 * norm(forward) * norm(up)) {
        throw new OptionError("up", `${camera.up} is zero or parallel to the viewing direction`);
    }
}

export function parseSize(value) {
    const items = typeof value === "string" ? value.toLowerCase().split("x") : value;
    if (!Array.isArray(items) || items.length !== 2) throw new OptionError("size", `${JSON.stringify(value)} is not WIDTHxHEIGHT`);
    const size = items.map((x) => toNumber("size", x));
    if (!size.every((x) => Number.isInteger(x) && x >= 1)) throw new OptionError("size", `${value} is not WIDTHxHEIGHT in whole numbers`);
    return size;
}

/** raymarch.model.budget.check_budget's sample limit: what export-html refuses, the page refuses. */
export function checkSamples(size, ssaa, limits) {
    const samples = size[0] * size[1] * ssaa * ssaa;
    if (samples > limits.samples) {
        throw new OptionError("size", `${size[0]}x${size[1]} with --ssaa ${ssaa} is ${samples.toLocaleString("en-US")} samples, more than the ` +
                                      `${limits.samples.toLocaleString("en-US")} (2^28) one picture may trace; lower --size or --ssaa`);
    }
}
