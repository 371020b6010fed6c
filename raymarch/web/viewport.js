// raymarch's explorer: the canvas's size, fullscreen, and the pointers and touches on it.
//
// navigation.js and capture.js import this module; raymarch/web/page.py inlines it before them,
// so the page stays one file and the notebook widget one ES module. All the modules share one
// scope there, so each top-level name is declared in one module only.

/** The drawing buffer for a canvas box of css = [width, height] CSS pixels: css x ratio
 * (devicePixelRatio) device pixels, or device, the box in device pixels where the browser gives
 * it, scaled down (the aspect kept) until width x height x ssaa^2 is within samples (the budget
 * of one picture, raymarch.model.budget) and each side within most (the GL's largest). */
export function fitSize(css, ratio, ssaa, samples, most, device = null) {
    let width = Math.max(1, device ? device[0] : Math.round(css[0] * ratio));
    let height = Math.max(1, device ? device[1] : Math.round(css[1] * ratio));
    const budget = samples / (ssaa * ssaa);
    const k = Math.min(1.0, Math.sqrt(budget / (width * height)), most / Math.max(width, height));
    if (k < 1.0) {
        width = Math.max(1, Math.min(most, Math.floor(width * k)));
        height = Math.max(1, Math.min(most, Math.floor(height * k)));
        if (width * height > budget) height = Math.max(1, Math.floor(budget / width));
    }
    return [width, height];
}

/** Fitting: while it is on (a page written without --size, or fullscreen) the canvas fills what
 * the panel leaves of its box and its drawing buffer follows its size in device pixels; off, the
 * buffer is the fixed size and its CSS box that many CSS pixels, scaled down to a narrower box. */
export class Fitter {
    constructor(explorer, wanted) {
        this.explorer = explorer;
        this.wanted = Boolean(wanted);
        this.fullscreen = false;
        this.fixed = explorer.size.slice();
        this.box = null;  // { css: [w, h], device: [w, h] or null, ratio }: the canvas's last observed box
        this.observer = typeof ResizeObserver === "function" ? new ResizeObserver((entries) => this._observed(entries)) : null;
        const listen = (target, type, handler) => explorer._listen(target, type, handler);
        listen(window, "resize", () => this.refit());  // a new devicePixelRatio (browser zoom, another screen)
        listen(document, "fullscreenchange", () => {
            this.fullscreen = document.fullscreenElement === explorer.root;
            this.apply();
        });
        explorer.cleanups.push(() => { if (this.observer) this.observer.disconnect(); });
    }

    get fitting() {
        return this.wanted || this.fullscreen;
    }

    /** Puts the canvas in the mode: fitting (observed) or the fixed size. */
    apply() {
        const { explorer } = this;
        const canvas = explorer.canvas;
        explorer.root.classList.toggle("rm-fit", this.fitting);
        if (this.observer) this.observer.disconnect();
        this.box = null;
        if (this.fitting && this.observer) {
            try {
                this.observer.observe(canvas, { box: "device-pixel-content-box" });
            } catch (error) {
                this.observer.observe(canvas);  // a browser without the device-pixel box
            }
        } else if (!this.fitting && (explorer.size[0] !== this.fixed[0] || explorer.size[1] !== this.fixed[1])) {
            explorer.set({ size: this.fixed }, { fitted: true });
        }
        explorer._canvasStyle();
        if (explorer.controls && explorer.controls.fullscreen) {
            explorer.controls.fullscreen.textContent = this.fullscreen ? "leave fullscreen" : "fullscreen";
        }
    }

    _observed(entries) {
        const entry = entries[entries.length - 1];
        const pixels = entry.devicePixelContentBoxSize && entry.devicePixelContentBoxSize[0];
        const css = [entry.contentRect.width, entry.contentRect.height];
        if (!(css[0] > 0 && css[1] > 0)) return;  // not laid out (hidden)
        this.box = { css, device: pixels ? [pixels.inlineSize, pixels.blockSize] : null, ratio: window.devicePixelRatio || 1 };
        this.refit();
    }

    /** The buffer size fitting gives for ssaa (the explorer's when null), or null when not fitting. */
    size(ssaa = null) {
        if (!this.fitting || this.box === null) return null;
        const explorer = this.explorer;
        const most = explorer.renderer ? explorer.renderer.maxSize : 8192;
        const ratio = window.devicePixelRatio || 1;
        // The device-pixel box snaps exactly; one observed at another ratio, or that disagrees with
        // devicePixelRatio (an emulated ratio), gives way to the CSS box times the ratio.
        const device = this.box.device;
        const exact = device && this.box.ratio === ratio && device.every((d, i) => Math.abs(d - this.box.css[i] * ratio) <= 1.0);
        return fitSize(this.box.css, ratio, ssaa === null ? explorer.ssaa : ssaa,
                       explorer.model.limits.samples, most, exact ? device : null);
    }

    refit() {
        const size = this.size();
        const explorer = this.explorer;
        if (size === null || explorer.failed) return;
        if (size[0] !== explorer.size[0] || size[1] !== explorer.size[1]) explorer.set({ size }, { moving: true, fitted: true });
    }

    /** A size given outright (set, a link): the fixed size from now on, and the end of fitting to the window. */
    given(size) {
        this.fixed = size.slice();
        if (this.wanted) {
            this.wanted = false;
            this.apply();
        }
    }

    toggleFullscreen() {
        const root = this.explorer.root;
        if (document.fullscreenElement === root) return document.exitFullscreen();
        if (!document.fullscreenEnabled || typeof root.requestFullscreen !== "function") {
            return Promise.reject(new Error("fullscreen is not allowed here"));
        }
        return root.requestFullscreen();
    }
}

/** Drags, pinches and two-finger pans on the canvas, from pointer events (mouse, pen, touch) or,
 * in a browser without them, touch events. One pointer orbits (pans with the right or middle
 * button, or Shift); two zoom by their spread about their midpoint and pan as it moves. */
export function bindGestures(explorer, canvas) {
    const listen = (type, handler, options) => explorer._listen(canvas, type, handler, options);
    const points = new Map();  // pointer id -> { x, y } in client pixels
    let mode = null, last = null;
    const reference = () => {
        const [a, b] = points.values();
        if (b) return { x: (a.x + b.x) / 2, y: (a.y + b.y) / 2, spread: Math.hypot(a.x - b.x, a.y - b.y) };
        return a ? { x: a.x, y: a.y, spread: 0 } : null;
    };
    const down = (id, x, y, pan) => {
        points.set(id, { x, y });
        mode = points.size >= 2 ? "pinch" : pan ? "pan" : "orbit";
        last = reference();
    };
    const move = (id, x, y) => {
        const point = points.get(id);
        if (!point || !last) return;
        point.x = x;
        point.y = y;
        const now = reference();
        const k = explorer._pixelScale();
        const dx = (now.x - last.x) * k, dy = (now.y - last.y) * k;  // canvas pixels
        if (mode === "pinch") {
            if (dx !== 0 || dy !== 0) explorer._move(explorer.pan(dx, dy));
            if (last.spread > 0 && now.spread > 0 && now.spread !== last.spread) {
                const rect = canvas.getBoundingClientRect();
                const factor = Math.min(Math.max(last.spread / now.spread, 0.5), 2.0);
                explorer._move(explorer.zoom(factor, (now.x - rect.left) * k, (now.y - rect.top) * k));
            }
        } else if (dx !== 0 || dy !== 0) {
            // Orbiting turns by the CSS pixels dragged, whatever the buffer's scale.
            explorer._move(mode === "pan" ? explorer.pan(dx, dy) : explorer.orbit(dx / k, dy / k));
        }
        last = now;
    };
    const up = (id) => {
        if (!points.delete(id)) return;
        if (points.size >= 2) mode = "pinch";
        else if (points.size === 1) mode = mode === "pan" ? "pan" : "orbit";  // a pinch left with one finger orbits
        else mode = null;
        last = reference();
    };
    if (typeof PointerEvent === "function") {
        listen("pointerdown", (event) => {
            canvas.focus();
            try { canvas.setPointerCapture(event.pointerId); } catch (error) { /* a pointer already gone */ }
            down(event.pointerId, event.clientX, event.clientY, event.button === 2 || event.button === 1 || event.shiftKey);
            event.preventDefault();
        });
        listen("pointermove", (event) => move(event.pointerId, event.clientX, event.clientY));
        const end = (event) => {
            up(event.pointerId);
            if (canvas.hasPointerCapture(event.pointerId)) canvas.releasePointerCapture(event.pointerId);
        };
        listen("pointerup", end);
        listen("pointercancel", end);
        // touch-action: none keeps the page from panning; this keeps browsers that ignore it for
        // pinches (iOS) from zooming the page under two fingers.
        listen("touchmove", (event) => { if (event.touches.length > 1) event.preventDefault(); }, { passive: false });
    } else {
        const each = (event, action) => {
            event.preventDefault();
            for (const touch of event.changedTouches) action(`touch${touch.identifier}`, touch);
        };
        listen("touchstart", (event) => each(event, (id, t) => down(id, t.clientX, t.clientY, false)), { passive: false });
        listen("touchmove", (event) => each(event, (id, t) => move(id, t.clientX, t.clientY)), { passive: false });
        listen("touchend", (event) => each(event, (id) => up(id)), { passive: false });
        listen("touchcancel", (event) => each(event, (id) => up(id)), { passive: false });
    }
}
