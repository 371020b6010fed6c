// raymarch's explorer: the page around the canvas. The panel's controls (surface, parameters,
// pattern, light, camera, picture), what they show after every change, and the progress line.

import { describeRange } from "./checks.js";
import { declared } from "./declared.js";
import { pyRepr } from "./metadata.js";
import { cameraLight, clipBox, clipHalfSize } from "./model.js";
import { allowedTexture, surfacesWhere } from "./options.js";
import { recordControl } from "./record.js";
import { real } from "./vec.js";

/** A DOM element: attributes (text: its text, className: its class) and children. */
export function element(tag, attributes = {}, children = []) {
    const node = document.createElement(tag);
    for (const [key, value] of Object.entries(attributes)) {
        if (key === "text") node.textContent = value;
        else if (key === "className") node.className = value;
        else node.setAttribute(key, value);
    }
    for (const child of children) node.append(child);
    return node;
}

/** Fixed: the buffer's size in CSS pixels, scaled down (aspect kept) to a narrower box (CSS
 * max-width: 100%); fitting: the box the stylesheet gives it. */
export function canvasStyle(explorer) {
    const fit = Boolean(explorer.fitter && explorer.fitter.fitting);
    explorer.canvas.style.width = fit ? "" : `${explorer.size[0]}px`;
    explorer.canvas.style.height = fit ? "" : "auto";
}

/** The explorer's page in its root: the canvas, the message shown on failure, and the panel. */
export function buildPage(explorer) {
    const root = explorer.root;
    root.classList.add("raymarch-explorer");
    root.dataset.raymarch = "drawing";
    root.replaceChildren();
    explorer.canvas = element("canvas", { className: "rm-canvas", tabindex: "0", width: String(explorer.size[0]), height: String(explorer.size[1]),
                                      "aria-label": "the surface; drag to orbit, right-drag to pan, wheel to zoom, WASD to fly" });
    if (explorer.standalone) explorer.canvas.id = "raymarch";
    canvasStyle(explorer);
    explorer.message = element("div", { className: "rm-message", role: "alert" });
    explorer.message.hidden = true;
    const view = element("div", { className: "rm-view" }, [explorer.canvas, explorer.message]);
    explorer.panel = element("div", { className: "rm-panel" });
    root.append(view, explorer.panel);
    explorer.controls = {};
    buildPanel(explorer);
}

function labelledRow(label, ...controls) {
    return element("label", { className: "rm-row" }, [element("span", { className: "rm-label", text: label }), ...controls]);
}

function selectControl(explorer, name, choices, onChange) {
    const select = element("select", { name });
    for (const [value, text] of choices) select.append(element("option", { value, text }));
    select.addEventListener("change", () => tryChange(explorer, () => onChange(select.value)));
    return select;
}

/** Runs a change from a control; a refused one is said in the panel. */
export function tryChange(explorer, action) {
    try {
        action();
        explorer.errorLine.textContent = "";
    } catch (error) {
        refuse(explorer, error.message);
    }
}

/** Says why a value was refused; the next change that succeeds clears it and puts the current
 * values back in every box, the refused one too. */
export function refuse(explorer, message) {
    explorer.errorLine.textContent = message;
    explorer.refusal = true;
    syncPanel(explorer);
}

/** The panel's sections, then the line that says what was refused and the help. */
function buildPanel(explorer) {
    const panel = explorer.panel;
    const section = (title, controls) => {
        const s = element("fieldset", { className: "rm-section" }, [element("legend", { text: title })]);
        panel.append(s);
        controls(explorer, s);
        declaredControls(explorer, s, title.toLowerCase());
    };
    explorer.controls.declared = [];
    section("Surface", surfaceControls);
    section("Pattern", patternControls);
    section("Light", lightControls);
    section("Camera", cameraControls);
    section("Picture", pictureControls);
    explorer.errorLine = element("div", { className: "rm-error", role: "status" });
    panel.append(explorer.errorLine, element("div", { className: "rm-help",
        text: "drag: orbit · right-drag or shift-drag: pan · wheel: zoom to the cursor · W A S D, Q E: fly · arrows: look around · shift: faster · " +
              "two fingers: pinch to zoom, move to pan · f: fullscreen" }));
}

/** The bounds selector's entry for any axis-aligned box (--box), with its extent once one is set. */
const CORNERS_LABEL = "box x0..x1 × y0..y1 × z0..z1";

/** A number short enough for a label: at most four significant digits. */
function shortNumber(x) {
    return String(Number(x.toPrecision(4)));
}

/** The surface, its parameters, sheet or solid, and the clip bounds. */
function surfaceControls(explorer, surface) {
    const model = explorer.model;
    const c = explorer.controls;
    c.surface = selectControl(explorer, "surface", Object.entries(model.surfaces).map(([name]) => [name, name]), (v) => explorer.set({ surface: v }));
    surface.append(labelledRow("surface", c.surface));
    c.title = element("div", { className: "rm-note" });
    surface.append(c.title);
    c.parameters = {};
    for (const name of Object.keys(model.parameters)) {
        const slider = element("input", { type: "range", name });
        const box = element("input", { type: "text", name: `${name}-value`, className: "rm-value", size: "7" });
        const entry = { slider, box, row: labelledRow(name, slider, box) };
        const fromSlider = () => {
            const spec = parameterSpec(explorer, name);
            const x = Number(slider.value);
            return spec.allow_infinity && x > spec.ui_high ? "inf" : x;
        };
        slider.addEventListener("input", () => tryChange(explorer, () => explorer.set({ [name]: fromSlider() }, { moving: true })));
        slider.addEventListener("change", () => tryChange(explorer, () => explorer.set({ [name]: fromSlider() })));
        box.addEventListener("change", () => tryChange(explorer, () => explorer.set({ [name]: box.value })));
        c.parameters[name] = entry;
        surface.append(entry.row);
    }
    c.solid = selectControl(explorer, "solid", [["none", "the surface"], ["sheet", "a sheet |f - c| < t"], ["positive", "the solid f > c"],
                                                ["negative", "the solid f < c"]], (v) => {
        if (v === "sheet") explorer.set({ solid: null, thickness: explorer.scene.thickness > 0 ? explorer.scene.thickness : 0.2 });
        else explorer.set({ solid: v, thickness: 0.0 });
    });
    c.thickness = element("input", { type: "range", name: "thickness", min: "0.001", max: "1", step: "0.001", "aria-label": "half-thickness t of the sheet" });
    c.thicknessBox = element("input", { type: "text", name: "thickness-value", className: "rm-value", size: "7" });
    c.thickness.addEventListener("input", () => tryChange(explorer, () => explorer.set({ thickness: Number(c.thickness.value) }, { moving: true })));
    c.thickness.addEventListener("change", () => tryChange(explorer, () => explorer.set({ thickness: Number(c.thickness.value) })));
    c.thicknessBox.addEventListener("change", () => tryChange(explorer, () => explorer.set({ thickness: c.thicknessBox.value })));
    c.solidRow = labelledRow("draw", c.solid);
    c.thicknessRow = labelledRow("thickness", c.thickness, c.thicknessBox);
    surface.append(c.solidRow, c.thicknessRow);
    c.boundsMode = selectControl(explorer, "bounds", [["cell", "one period cell"], ["none", "unbounded lattice"], ["box", "box [-B, B]³"],
                                                      ["corners", CORNERS_LABEL]], (v) => {
        const scene = explorer.scene;
        const half = scene.box === null && typeof scene.bounds === "number" ? scene.bounds : (clipHalfSize(model, scene) || 2 * scene.r);
        if (v === "box") explorer.set({ bounds: half });
        else if (v === "corners") explorer.set({ box: (clipBox(model, scene) || [[-half, -half, -half], [half, half, half]]).flat() });
        else explorer.set({ bounds: v });
    });
    c.boundsBox = element("input", { type: "text", name: "bounds-value", className: "rm-value", size: "7", "aria-label": "half-size B of the box" });
    c.boundsBox.addEventListener("change", () => tryChange(explorer, () => explorer.set({ bounds: c.boundsBox.value })));
    c.cornersBox = element("input", { type: "text", name: "box-value", className: "rm-value", size: "24",
                                      "aria-label": "the box's corners X0,Y0,Z0,X1,Y1,Z1" });
    c.cornersBox.addEventListener("change", () => tryChange(explorer, () => explorer.set({ box: c.cornersBox.value })));
    surface.append(labelledRow("bounds", c.boundsMode, c.boundsBox, c.cornersBox));
}

/** The pattern worn on the {4,6} tiling, its mode and kind, and the colour classes. */
function patternControls(explorer, pattern) {
    const model = explorer.model;
    const c = explorer.controls;
    const patterns = Object.entries(explorer.config.patterns).map(([name, p]) => [name, p.label || name]);
    c.texture = selectControl(explorer, "texture", [["none", "none"], ...patterns], (v) => explorer.set({ texture: v }));
    c.textureMode = selectControl(explorer, "texture_mode", model.texture_modes.map((m) => [m, m]), (v) => explorer.set({ texture_mode: v }));
    c.textureKind = selectControl(explorer, "texture_kind", model.texture_kinds.map((m) => [m, m]), (v) => explorer.set({ texture_kind: v }));
    c.colors = element("input", { type: "number", name: "colors", min: "0", max: "64", step: "1", className: "rm-value" });
    c.colors.addEventListener("change", () => tryChange(explorer, () => explorer.set({ colors: Number(c.colors.value) })));
    c.patternNote = element("div", { className: "rm-note" });
    pattern.append(labelledRow("pattern", c.texture), labelledRow("mode", c.textureMode), labelledRow("kind", c.textureKind),
                   labelledRow("colour classes", c.colors), c.patternNote);
}

/** A slider for each declared field whose control ("slider", section, low, high, step, label) is
 * in this section (raymarch.model.declare.Param.control): the page names none of them. */
function declaredControls(explorer, section, name) {
    for (const owner of ["scene", "camera"]) {
        for (const param of declared(explorer.model, owner)) {
            if (param.control === null || param.control[0] !== "slider" || param.control[1] !== name) continue;
            const [, , low, high, step, label] = param.control;
            const slider = element("input", { type: "range", name: param.name, min: String(low), max: String(high), step: String(step), "aria-label": label });
            slider.title = param.help;
            slider.addEventListener("input", () => tryChange(explorer, () => explorer.set({ [param.name]: Number(slider.value) }, { moving: true })));
            slider.addEventListener("change", () => tryChange(explorer, () => explorer.set({ [param.name]: Number(slider.value) })));
            explorer.controls.declared.push({ owner, name: param.name, slider });
            section.append(labelledRow(param.name.replace(/_/g, " "), slider));
        }
    }
}

/** The key light (tied to the camera or fixed) and shadows. */
function lightControls(explorer, light) {
    const c = explorer.controls;
    c.light = selectControl(explorer, "light", [["camera", "tied to the camera"], ["fixed", "fixed in the world"]], (v) => {
        if (v === "camera") explorer.set({ light: null });
        else explorer.set({ light: cameraLight(explorer.camera) });
    });
    c.lightVector = element("input", { type: "text", name: "light-value", className: "rm-value rm-wide", size: "16", "aria-label": "direction towards the light X,Y,Z" });
    c.lightVector.addEventListener("change", () => tryChange(explorer, () => explorer.set({ light: c.lightVector.value })));
    c.shadows = element("input", { type: "checkbox", name: "shadows" });
    c.shadows.addEventListener("change", () => tryChange(explorer, () => explorer.set({ shadows: c.shadows.checked })));
    light.append(labelledRow("key light", c.light), labelledRow("towards", c.lightVector), labelledRow("shadows", c.shadows));
}

/** The field of view, where the eye is, and a reset to the page's first view. */
function cameraControls(explorer, camera) {
    const c = explorer.controls;
    c.fov = element("input", { type: "range", name: "fov", min: "5", max: "120", step: "0.1", "aria-label": "vertical field of view" });
    c.fov.addEventListener("input", () => tryChange(explorer, () => explorer.set({ fov: Number(c.fov.value) }, { moving: true })));
    c.fov.addEventListener("change", () => tryChange(explorer, () => explorer.set({ fov: Number(c.fov.value) })));
    c.fovValue = element("span", { className: "rm-note" });
    c.eye = element("div", { className: "rm-note rm-vector" });
    const reset = element("button", { type: "button", name: "reset", text: "reset view" });
    reset.addEventListener("click", () => tryChange(explorer, () => explorer.set({ camera: explorer.config.camera })));
    camera.append(labelledRow("fov", c.fov, c.fovValue), c.eye, reset);
}

/** Saving, fullscreen, recording, the link (standalone page only) and the progress line. */
function pictureControls(explorer, output) {
    const c = explorer.controls;
    c.screenshot = element("button", { type: "button", name: "screenshot", className: "rm-screenshot", text: "save PNG" });
    if (explorer.standalone) c.screenshot.id = "screenshot";
    c.screenshot.addEventListener("click", () => explorer.download().catch((error) => refuse(explorer, error.message)));
    c.progress = element("div", { className: "rm-note rm-progress" });
    c.fullscreen = element("button", { type: "button", name: "fullscreen", className: "rm-fullscreen", text: "fullscreen",
                                       title: "the explorer on the whole screen (key f)" });
    c.fullscreen.addEventListener("click", () => explorer.toggleFullscreen());
    c.fullscreen.hidden = !document.fullscreenEnabled;
    output.append(c.screenshot, c.fullscreen, recordControl(explorer, (message) => refuse(explorer, message)));
    if (explorer.standalone) {  // the page has an address to copy; a notebook's view does not
        c.copyLink = element("button", { type: "button", name: "copy-link", className: "rm-copy-link", text: "copy link" });
        c.copyLink.addEventListener("click", () => explorer.copyLink());
        c.linkBox = element("input", { type: "text", name: "link", className: "rm-value rm-wide rm-link", readonly: "",
                                       "aria-label": "the link to this view: copy it from here" });
        c.linkBox.hidden = true;
        output.append(c.copyLink, c.linkBox);
    }
    output.append(c.progress);
}

/** A parameter's range on the current surface (the level c has each surface's own). */
function parameterSpec(explorer, name) {
    return name === "c" ? explorer.model.surfaces[explorer.scene.surface].level : explorer.model.parameters[name];
}

/** The controls show the current values; one being edited keeps its text unless all is true. */
export function syncPanel(explorer, all = false) {
    if (!explorer.controls || !explorer.controls.surface) return;
    const c = explorer.controls, s = explorer.scene, model = explorer.model;
    const fam = model.surfaces[s.surface];
    const put = (input, value) => { if (all || document.activeElement !== input) input.value = value; };
    put(c.surface, s.surface);
    c.title.textContent = fam.title;
    for (const [name, entry] of Object.entries(c.parameters)) {
        const spec = parameterSpec(explorer, name);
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
    const box = s.box === null || s.box === undefined ? null : s.box;
    put(c.boundsMode, box !== null ? "corners" : s.bounds === null ? "none" : s.bounds === "cell" ? "cell" : "box");
    c.boundsBox.hidden = box !== null || typeof s.bounds !== "number";
    if (typeof s.bounds === "number") put(c.boundsBox, pyRepr(s.bounds));
    c.cornersBox.hidden = box === null;
    c.boundsMode.querySelector("option[value=corners]").textContent = box === null ? CORNERS_LABEL
        : `box ${[0, 1, 2].map((i) => `${shortNumber(box[i])}..${shortNumber(box[i + 3])}`).join(" × ")}`;
    if (box !== null) put(c.cornersBox, box.map(pyRepr).join(","));
    put(c.textureMode, s.texture_mode);
    put(c.textureKind, s.texture_kind);
    put(c.colors, String(s.colors));
    const wearable = allowedTexture(model, s, "probe") !== null;
    put(c.texture, explorer.wantedTexture === null ? "none" : explorer.wantedTexture);
    c.patternNote.textContent = wearable || explorer.wantedTexture === null ? "" :
        `not drawn here: patterns follow the {4,6} tiling of ${surfacesWhere(model, "textured")} as bare surfaces ` +
        "(schwarz for |c| < 1, triple-cos at s = 1 with 0 < h < 2)";
    put(c.light, s.light === null ? "camera" : "fixed");
    c.lightVector.disabled = s.light === null;
    put(c.lightVector, (s.light === null ? cameraLight(explorer.camera) : s.light).map((x) => x.toFixed(4)).join(","));
    c.shadows.checked = s.shadows;
    for (const entry of c.declared) put(entry.slider, String(real(explorer[entry.owner][entry.name])));
    put(c.fov, String(explorer.camera.fov));
    c.fovValue.textContent = `${explorer.camera.fov.toFixed(1)}°`;
    const v = (x) => x.map((y) => y.toFixed(3)).join(", ");
    c.eye.textContent = `eye ${v(explorer.camera.eye)} · target ${v(explorer.camera.target)}`;
}

/** The progress line: what is being drawn, or the finished frame's size and samples, and the time of a pass. */
export function showProgress(explorer) {
    if (!explorer.controls || !explorer.controls.progress) return;
    const status = explorer.root.dataset.raymarch;
    const spp = explorer.passSecondsPerPixel;
    const timing = spp === null ? "" : ` · ${(spp * explorer.size[0] * explorer.size[1] * 1000).toFixed(0)} ms a pass`;
    const text = status === "ready" ? `${explorer.size[0]}×${explorer.size[1]}, ${explorer.ssaa}×${explorer.ssaa} samples${timing}` : `${explorer.progress || "drawing"}${timing}`;
    explorer.controls.progress.textContent = text;
}
