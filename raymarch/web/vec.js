// raymarch's explorer: small vector math and helpers the other modules share (imported, so each
// module names what it uses; page.py inlines them all into one scope).

export const TAU = 2.0 * Math.PI;

export const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
export const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const norm = (a) => Math.sqrt(dot(a, a));
export const normalize = (a) => { const n = norm(a); return [a[0] / n, a[1] / n, a[2] / n]; };
export const clamp = (x, lo, hi) => Math.min(Math.max(x, lo), hi);
/** A table's own entry only: a name such as "constructor" or "__proto__" is not in any table. */
export const has = (table, name) => typeof name === "string" && table !== null && typeof table === "object" && Object.hasOwn(table, name);

/** Rotation of v about the unit axis k by angle (Rodrigues). */
export function rotate(v, k, angle) {
    const c = Math.cos(angle), s = Math.sin(angle);
    return add(add(scale(v, c), scale(cross(k, v), s)), scale(k, dot(k, v) * (1.0 - c)));
}

/** numpy's round: halves to even. */
export function roundHalfEven(x) {
    return Math.abs(x % 1) === 0.5 ? 2.0 * Math.round(x / 2.0) : Math.round(x);
}

/** A parameter value as a number: Scene.to_dict writes an infinite p as "inf". */
export function real(value) {
    return value === "inf" ? Infinity : value;
}
