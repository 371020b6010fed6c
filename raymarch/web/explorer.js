// raymarch's explorer: the desktop's shaders drawn with WebGL2, in a page of its own
// (`raymarch export-html`) or in a notebook (raymarch.web.widget.Explorer, through anywidget).
//
// Everything a frame needs comes in one config object written by raymarch/web/page.py: the
// GLSL of shaders/ in the "es" dialect, the tables of raymarch.model (surfaces, parameters,
// tracers, pattern modes), the pattern images as data: URLs, the scene and camera, and the
// uniforms Python's raymarch.gl.uniforms.frame_uniforms gives for them (checked against
// frameUniforms, model.js, on start-up; tests/test_web.py checks many more).
//
// The script interface (docs/web.md): the root element's data-raymarch is "drawing" while work
// is under way and "ready" once the full-resolution, fully supersampled frame is on the
// canvas; window.raymarch.set({...}) and .state() in the standalone page.
//
// This module holds the Explorer's state and its changes; the modules it imports do the rest,
// each given the explorer. raymarch/web/page.py inlines them all before this one (each once,
// in the order they import each other), so the page stays one file and the widget one module.

import { benchmark, download, screenshot, screenshotBytes, scriptInterface } from "./capture.js";
import { OptionError, checkCamera, checkSamples } from "./checks.js";
import { applyFragment, bindFragment, copyLink, viewFragment } from "./fragment.js";
import { bindInput, orbit, pan, pixelScale, zoom } from "./navigation.js";
import { allowedTexture, checkScene, readChanges } from "./options.js";
import { buildPage, canvasStyle, refuse, showProgress, syncPanel } from "./panel.js";
import { MissingWebGL2, WebRenderer } from "./renderer.js";
import { MOVING_MS, runFrames } from "./scheduler.js";
import { Fitter } from "./viewport.js";

// What other code imports from explorer.js, wherever it now lives.
export {
    aoSamples, basis, blendWeights, boxUniforms, cameraLight, cameraUniforms, clipBox, clipHalfSize, featureScale, frameUniforms,
    period, pixelAngle, prelude, sceneUniforms, selfCheck, shaderEye, shaderSurface, srgbToLinear, tanHalfFov, toleranceFor, tracingUniforms, variant,
    withDefines,
} from "./model.js";
export { encodePng, pngMetadata, pyJson, pyRepr, reproduceCommand, shellQuote } from "./metadata.js";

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
        buildPage(this);
        try {
            this.renderer = new WebRenderer(this.canvas, config);
        } catch (error) {
            this._fail(error);
            return;
        }
        this._listen(this.canvas, "webglcontextlost", (event) => { event.preventDefault(); this._fail(new Error("the WebGL context was lost")); });
        this.fitter = new Fitter(this, config.fit);
        this.fitter.apply();
        bindInput(this);
        if (this.standalone) bindFragment(this);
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
        const read = readChanges(this, changes);
        const { scene, camera, ssaa, wanted, given } = read;
        let size = read.size;
        checkScene(this.model, scene, given);
        checkCamera(camera);
        const fit = !given.has("size") && this.fitter ? this.fitter.size(ssaa) : null;  // fitting: the size follows ssaa's budget
        if (fit !== null) size = fit;
        checkSamples(size, ssaa, this.model.limits);
        if (this.renderer && (size[0] > this.renderer.maxSize || size[1] > this.renderer.maxSize)) {
            throw new OptionError("size", `${size[0]}x${size[1]} is more than this browser's ${this.renderer.maxSize} pixels per side`);
        }
        scene.texture = allowedTexture(this.model, scene, wanted);
        this.wantedTexture = wanted;
        this.scene = scene;
        this.camera = camera;
        if (size[0] !== this.size[0] || size[1] !== this.size[1]) {
            this.size = size;
            this.canvas.width = size[0];
            this.canvas.height = size[1];
            canvasStyle(this);
        }
        if (given.has("size") && !fitted && this.fitter) this.fitter.given(size);
        this.ssaa = ssaa;
        this._changed(moving);
        return this.state();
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
    screenshotBytes(extra = null) {
        return screenshotBytes(this, extra);
    }

    /** screenshotBytes as base64 (what a test driver can carry). */
    screenshot() {
        return screenshot(this);
    }

    /** Saves the screenshot as a download named raymarch.png. */
    download(name = "raymarch.png") {
        return download(this, name);
    }

    /** Milliseconds of passes full-resolution single-sample passes, each waited for. */
    benchmark(passes = 3) {
        return benchmark(this, passes);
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
        syncPanel(this, refused);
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
        showProgress(this);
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
        runFrames(this).catch((error) => this._fail(error));
    }

    // -- what the other modules call back (viewport.js, navigation.js, the panel) ---------------------

    /** Fixed or fitting, the canvas's CSS box (panel.js). */
    _canvasStyle() {
        canvasStyle(this);
    }

    /** Enters or leaves fullscreen (the explorer's root: canvas and panel); the canvas fits the screen there. */
    toggleFullscreen() {
        return this.fitter.toggleFullscreen().catch((error) => refuse(this, `fullscreen: ${error.message}`));
    }

    /** Copies the link to this view to the clipboard, or shows it to copy (fragment.js). */
    copyLink() {
        return copyLink(this);
    }

    /** The view as a URL fragment (fragment.js). */
    fragment() {
        return viewFragment(this);
    }

    applyFragment(text) {
        applyFragment(this, text);
    }

    /** addEventListener, undone by destroy. */
    _listen(target, type, handler, options) {
        target.addEventListener(type, handler, options);
        this.cleanups.push(() => target.removeEventListener(type, handler, options));
    }

    _pixelScale() {
        return pixelScale(this);
    }

    orbit(dx, dy) {
        return orbit(this, dx, dy);
    }

    pan(dx, dy) {
        return pan(this, dx, dy);
    }

    zoom(factor, x, y) {
        return zoom(this, factor, x, y);
    }

    _move(changes) {
        try { this.set(changes, { moving: true }); } catch (error) { /* a degenerate step is skipped */ }
    }
}

/** The explorer in root; in the standalone page also window.raymarch. */
export function createExplorer(root, config, options = {}) {
    const explorer = new Explorer(root, config, options);
    if (options.standalone) window.raymarch = scriptInterface(explorer, config);
    return explorer;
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
