// raymarch's explorer: the scene's and camera's fields as Python declares them
// (raymarch.model.declare, given as model.declarations by raymarch.web.page.model_tables):
// their defaults, when each is read, which the animator sweeps, and how a value is shown in a
// message. The checks, uniforms, stored command, link and panel read these, not copies.

import { real } from "./vec.js";

/** The declared fields of owner ("scene" or "camera"), in declaration order. */
export function declared(model, owner) {
    return model.declarations[owner];
}

/** The declaration of one field of owner, or undefined. */
export function declaration(model, owner, name) {
    return declared(model, owner).find((param) => param.name === name);
}

/** Whether two plain values (numbers, "inf", strings, null, lists) are equal, as Python's == on them. */
export function sameValue(a, b) {
    if (Array.isArray(a) || Array.isArray(b)) {
        return Array.isArray(a) && Array.isArray(b) && a.length === b.length && a.every((x, i) => sameValue(x, b[i]));
    }
    if (a === null || a === undefined || b === null || b === undefined) return (a ?? null) === (b ?? null);
    return real(a) === real(b);
}

/** raymarch.model.declare.holds: whether any [field, op, value] of when holds for values ("!=" or ">"). */
export function holds(when, values) {
    return when.some(([name, op, value]) => (op === "!=" ? !sameValue(values[name], value) : real(values[name]) > real(value)));
}

/** Whether a declared field is read for these values (no read_when: always). */
export function isRead(param, values) {
    return param.read_when === null || holds(param.read_when, values);
}

/** raymarch.model.animation.SWEEPABLE less the section plane: the declared fields swept, scene then camera. */
export function sweepable(model) {
    return [...declared(model, "scene"), ...declared(model, "camera")].filter((param) => param.sweep).map((param) => param.name);
}

/** Scene.capped, whether a sheet or solid is drawn: the rule (raymarch.model.scene._CAPPED) under which
 * the caps' colour is read. */
export function capped(model, scene) {
    return holds(declaration(model, "scene", "cap_color").read_when, scene);
}
