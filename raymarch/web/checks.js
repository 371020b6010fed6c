// raymarch's explorer: the values of render's options, read and checked as Python checks them
// (raymarch.cli.options, raymarch.model), refused with Python's words.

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

export function toBoolean(option, value) {
    if (typeof value === "boolean") return value;
    const text = String(value).trim().toLowerCase();
    if (["1", "true", "yes", "on"].includes(text)) return true;
    if (["0", "false", "no", "off"].includes(text)) return false;
    throw new OptionError(option, `${JSON.stringify(value)} is not true or false`);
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
