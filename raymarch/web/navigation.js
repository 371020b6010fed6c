// raymarch's explorer: moving the camera. Orbit, pan and zoom (viewport.js's gestures and the
// wheel call them), and flying with the keys at a speed that does not depend on the frame rate.

import { basis, featureScale, tanHalfFov } from "./model.js";
import { add, clamp, cross, dot, norm, normalize, rotate, scale, sub } from "./vec.js";
import { bindGestures } from "./viewport.js";

/** The longest time one fly step integrates (seconds): only a gap such as a stalled page is cut. */
const MAX_FLY_STEP = 1.0;
const FLY_KEYS = new Set(["w", "a", "s", "d", "q", "e", "ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown"]);

/** Canvas pixels (drawing buffer) per CSS pixel. */
export function pixelScale(explorer) {
    const rect = explorer.canvas.getBoundingClientRect();
    return rect.width > 0 ? explorer.size[0] / rect.width : 1;
}

/** The eye orbited about the target by a drag of (dx, dy) CSS pixels, stopping short of the up vector's poles. */
export function orbit(explorer, dx, dy) {
    const c = explorer.camera;
    const up = normalize(c.up);
    let offset = rotate(sub(c.eye, c.target), up, -dx * 0.008);
    const angle = Math.acos(clamp(dot(normalize(offset), up), -1, 1));
    const wanted = clamp(angle - dy * 0.008, 0.02, Math.PI - 0.02);
    const axis = cross(up, offset);
    if (norm(axis) > 0) offset = rotate(offset, normalize(axis), wanted - angle);
    return { eye: add(c.target, offset) };
}

/** Eye and target moved by a drag of (dx, dy) canvas pixels: the plane of the target follows the cursor. */
export function pan(explorer, dx, dy) {
    const c = explorer.camera;
    const [, right, up] = basis(c);
    const perPixel = 2.0 * norm(sub(c.target, c.eye)) * tanHalfFov(c) / explorer.size[1];
    const move = add(scale(right, -dx * perPixel), scale(up, dy * perPixel));
    return { eye: add(c.eye, move), target: add(c.target, move) };
}

/** Zoom by factor (below 1: closer) about the point under canvas pixel (x, y), y from the top. */
export function zoom(explorer, factor, x, y) {
    const c = explorer.camera;
    const [forward, right, up] = basis(c);
    const [width, height] = explorer.size;
    const tan = tanHalfFov(c);
    const film = [(2.0 * x / width - 1.0) * tan * width / height, (1.0 - 2.0 * y / height) * tan];
    const ray = normalize(add(forward, add(scale(right, film[0]), scale(up, film[1]))));
    const pivot = add(c.eye, scale(ray, norm(sub(c.target, c.eye)) / dot(ray, forward)));
    const toward = (p) => add(pivot, scale(sub(p, pivot), factor));
    return { eye: toward(c.eye), target: toward(c.target) };
}

/** The mouse, wheel and keys on the canvas (keys on the whole window in the standalone page). */
export function bindInput(explorer) {
    const canvas = explorer.canvas;
    explorer._listen(canvas, "contextmenu", (event) => event.preventDefault());
    bindGestures(explorer, canvas);
    explorer._listen(canvas, "wheel", (event) => {
        event.preventDefault();
        const lines = event.deltaMode === 1 ? 16 : event.deltaMode === 2 ? 400 : 1;
        const factor = clamp(Math.exp(event.deltaY * lines * 0.0015), 0.5, 2.0);
        const rect = canvas.getBoundingClientRect();
        const k = pixelScale(explorer);
        explorer._move(zoom(explorer, factor, (event.clientX - rect.left) * k, (event.clientY - rect.top) * k));
    }, { passive: false });
    const keyTarget = explorer.standalone ? window : canvas;
    const typing = (event) => event.target instanceof HTMLInputElement || event.target instanceof HTMLSelectElement || event.target instanceof HTMLTextAreaElement;
    // Every change of the held keys or of Shift first flies the time up to it with the keys held
    // until then, so the distance is the speed times the time held, whatever the frame rate.
    const shift = (event) => {
        if (event.shiftKey === explorer.fast) return;
        flyTo(explorer, performance.now());
        explorer.fast = event.shiftKey;
    };
    explorer._listen(keyTarget, "keydown", (event) => {
        if (typing(event) || event.ctrlKey || event.metaKey || event.altKey) return;
        shift(event);
        const key = event.key.length === 1 ? event.key.toLowerCase() : event.key;
        if (key === "f" && !event.repeat) {
            event.preventDefault();
            explorer.toggleFullscreen();
            return;
        }
        if (!FLY_KEYS.has(key)) return;
        event.preventDefault();
        if (!explorer.keys.has(key)) {
            flyTo(explorer, performance.now());
            explorer.keys.add(key);
            if (!explorer.flying) fly(explorer);
        }
    });
    explorer._listen(keyTarget, "keyup", (event) => {
        shift(event);
        const key = event.key.length === 1 ? event.key.toLowerCase() : event.key;
        if (!explorer.keys.has(key)) return;
        flyTo(explorer, performance.now());
        explorer.keys.delete(key);
    });
    explorer._listen(window, "blur", () => explorer.keys.clear());
    explorer._listen(document, "visibilitychange", () => { if (document.hidden) explorer.keys.clear(); });
}

/** Flies while keys are held, a step each frame: W A S D Q E move the eye and target, arrows turn the view. */
function fly(explorer) {
    explorer.flying = true;
    explorer.flyLast = performance.now();
    const step = () => {
        if (explorer.keys.size === 0 || explorer.failed || explorer.destroyed) { explorer.flying = false; return; }
        flyTo(explorer, performance.now());
        requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
}

/** Moves the view as the held keys do from the last step to now (performance.now()'s
 * milliseconds): 2 feature sizes a second, Shift 4 times that, turning 1.2 radians a second.
 * Only a gap over MAX_FLY_STEP (a stalled page) counts as that much. */
function flyTo(explorer, now) {
    const elapsed = (now - explorer.flyLast) / 1000;
    if (!(elapsed > 0)) return;
    explorer.flyLast = now;
    if (explorer.keys.size === 0 || explorer.failed) return;
    const dt = Math.min(elapsed, MAX_FLY_STEP);
    const c = explorer.camera;
    const [forward, right, up] = basis(c);
    const feature = featureScale(explorer.model, explorer.scene);
    const speed = 2.0 * feature * dt * (explorer.fast ? 4.0 : 1.0);
    const has = (k) => explorer.keys.has(k);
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
    explorer._move({ eye, target: add(eye, view) });
}
