// raymarch's explorer: the view in the standalone page's address (#surface=...&eye=...), so a
// link reopens it: written as the view changes, read on opening and when it is edited.

import { declared } from "./declared.js";
import { pyRepr } from "./metadata.js";
import { optionNames } from "./options.js";
import { refuse } from "./panel.js";
import { real } from "./vec.js";

/** The fields a link does not carry: a page draws only the formula it was written with. */
const UNLINKED = ["formula"];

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

/** A declared field's value as a link writes it, to read back exactly: none for null, numbers as repr. */
function linkValue(param, value) {
    if (value === null || value === undefined) return "none";
    if (Array.isArray(value)) return value.map(pyRepr).join(",");
    if (typeof value === "number") return param.kind === "int" ? String(value) : pyRepr(value);
    if (typeof value === "boolean") return String(value);
    return param.kind === "real" ? pyRepr(real(value)) : String(value);
}

/** The view as a URL fragment: every declared scene and camera field by its name, the
 * supersampling and the size, in values that read back exactly. */
export function viewFragment(explorer) {
    const items = [];
    for (const [owner, values] of [["scene", explorer.scene], ["camera", explorer.camera]]) {
        for (const param of declared(explorer.model, owner)) {
            if (!UNLINKED.includes(param.name)) items.push([param.name, linkValue(param, values[param.name])]);
        }
    }
    items.push(["ssaa", String(explorer.ssaa)]);
    if (!(explorer.fitter && explorer.fitter.fitting)) items.push(["size", `${explorer.size[0]}x${explorer.size[1]}`]);  // fitting: the window's
    return items.map(([k, v]) => `${k}=${encodeURIComponent(v).replace(/%2C/g, ",")}`).join("&");
}

/** Applies a fragment viewFragment wrote (or one typed by hand); unknown names are skipped. */
export function applyFragment(explorer, text) {
    const params = new URLSearchParams(text.replace(/^#/, ""));
    const changes = {};
    const known = new Set(optionNames(explorer.model).filter((name) => !["scene", "camera", ...UNLINKED].includes(name)));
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
