// raymarch's explorer: the view in the standalone page's address (#surface=...&eye=...), so a
// link reopens it: written as the view changes, read on opening and when it is edited.

import { pyRepr } from "./metadata.js";
import { CAMERA_OPTIONS, SCENE_OPTIONS } from "./options.js";
import { refuse } from "./panel.js";
import { real } from "./vec.js";

/** Copies the link to this view (the page's address with the fragment) to the clipboard; where
 * the clipboard cannot be written (no secure context, no permission), shows it selected in a
 * box beside the button instead. Resolves with the link. */
export async function copyLink(explorer) {
    writeAddress(explorer);
    const link = location.href;
    const { copyLink: button, linkBox: box } = explorer.controls;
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

/** The view's fragment into the address, unless it is there: replaced, so moving about adds no history. */
function writeAddress(explorer) {
    const text = viewFragment(explorer);
    if (text === explorer.written) return;
    explorer.written = text;
    history.replaceState(null, "", `#${text}`);
}

/** The view as a URL fragment: render's option names, values that read back exactly. */
export function viewFragment(explorer) {
    const s = explorer.scene, c = explorer.camera;
    const num = (x) => pyRepr(real(x));
    const vec = (v) => v.map(pyRepr).join(",");
    const items = [["surface", s.surface]];
    for (const name of Object.keys(explorer.model.parameters)) items.push([name, num(s[name])]);
    items.push(["bounds", s.bounds === null ? "none" : typeof s.bounds === "number" ? pyRepr(s.bounds) : s.bounds],
               ["thickness", pyRepr(s.thickness)], ["solid", s.solid === null ? "none" : s.solid], ["color_by", s.color_by],
               ["color_range", s.color_range === null ? "none" : vec(s.color_range)], ["colormap", s.colormap],
               ["eye", vec(c.eye)], ["target", vec(c.target)], ["up", vec(c.up)], ["fov", pyRepr(c.fov)], ["far", pyRepr(c.far)],
               ["texture", s.texture === null ? "none" : s.texture], ["texture_kind", s.texture_kind], ["texture_mode", s.texture_mode],
               ["colors", String(s.colors)], ["light", s.light === null ? "camera" : vec(s.light)], ["fog", pyRepr(s.fog)],
               ["shadows", String(s.shadows)], ["color_positive", vec(s.color_positive)], ["color_negative", vec(s.color_negative)],
               ["sky_top", vec(s.sky_top)], ["sky_bottom", vec(s.sky_bottom)], ["cap_color", vec(s.cap_color)],
               ["transparent", String(s.transparent)], ["ssaa", String(explorer.ssaa)]);
    if (!(explorer.fitter && explorer.fitter.fitting)) items.push(["size", `${explorer.size[0]}x${explorer.size[1]}`]);  // fitting: the window's
    return items.map(([k, v]) => `${k}=${encodeURIComponent(v).replace(/%2C/g, ",")}`).join("&");
}

/** Applies a fragment viewFragment wrote (or one typed by hand); unknown names are skipped. */
export function applyFragment(explorer, text) {
    const params = new URLSearchParams(text.replace(/^#/, ""));
    const changes = {};
    const known = new Set([...Object.keys(explorer.model.parameters), ...SCENE_OPTIONS, ...CAMERA_OPTIONS, "background", "ssaa", "size"]);
    known.delete("formula");
    for (const [key, value] of params) {
        if (known.has(key.replace(/-/g, "_"))) changes[key] = value;
    }
    if (Object.keys(changes).length) explorer.set(changes);
}

/** The standalone page's address follows the view, and a link opened or typed sets it. */
export function bindFragment(explorer) {
    if (location.hash.length > 1) {
        try { applyFragment(explorer, location.hash); } catch (error) { refuse(explorer, `link: ${error.message}`); }
    }
    explorer.written = location.hash.replace(/^#/, "");
    let timer = null;
    explorer.onChange(() => {
        clearTimeout(timer);
        timer = setTimeout(() => {
            writeAddress(explorer);
            if (explorer.controls.linkBox && !explorer.controls.linkBox.hidden) explorer.controls.linkBox.value = location.href;
        }, 150);
    });
    explorer._listen(window, "hashchange", () => {
        const text = location.hash.replace(/^#/, "");
        if (text === explorer.written) return;
        explorer.written = text;
        try { applyFragment(explorer, text); } catch (error) { refuse(explorer, `link: ${error.message}`); }
    });
}
