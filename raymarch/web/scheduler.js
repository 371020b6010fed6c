// raymarch's explorer: the frame loop. Previews while the view moves; still, the full frame in
// N x N supersampled passes, each in bands of rows sized by the passes timed before, a few bands
// in flight at once so the GPU never waits for the page, and any change noticed within a few bands.

import { aoSamples } from "./model.js";
import { showProgress } from "./panel.js";
import { clamp } from "./vec.js";

/** How long after the last drag, wheel turn or key the view counts as moving (previews). */
export const MOVING_MS = 180;
/** What one band of a full-resolution pass, and a preview frame, should take. */
const BAND_SECONDS = 0.1;
const MAX_BANDS = 12;
/** Bands in flight at once: the GPU has the next while the page hears of the last. */
const IN_FLIGHT = 3;
const PREVIEW_SECONDS = 0.04;

const nextFrame = () => new Promise((resolve) => requestAnimationFrame(() => resolve()));

/** Draws until the newest frame is finished, then says ready (Explorer._kick runs it once at a time). */
export async function runFrames(explorer) {
    for (;;) {
        if (explorer.failed) { explorer.running = false; return; }
        const version = explorer.version;
        if (performance.now() < explorer.movingUntil) {
            await preview(explorer);
            await nextFrame();
            continue;
        }
        const done = await refine(explorer, version);
        if (done && version === explorer.version && performance.now() >= explorer.movingUntil) {
            explorer.running = false;
            explorer.progress = "";
            explorer._status("ready");
            return;
        }
    }
}

/** A whole full-resolution pass of pixels pixels in bands bands, drawn with a program already
 * warm, took seconds: nothing else (previews, passes cut short, a first draw that compiles the
 * program) is measured. "ms a pass" is the median of the last passes. Bands are sized by a
 * pass's work alone: seconds = work + bands x (a band's own cost, waiting for the GPU
 * included), fitted robustly (median slopes) over the last passes, so that more bands, each
 * adding its cost, do not make the next pass's bands smaller still. */
function measurePass(explorer, pixels, bands, seconds) {
    const recent = (explorer.passTimes || []).filter((m) => m.pixels === pixels).slice(-7);
    recent.push({ pixels, bands, seconds });
    explorer.passTimes = recent;
    const median = (xs) => { const v = xs.slice().sort((a, b) => a - b), h = v.length >> 1; return v.length % 2 ? v[h] : (v[h - 1] + v[h]) / 2; };
    const slopes = [];
    for (const [i, a] of recent.entries()) {
        for (const b of recent.slice(i + 1)) if (a.bands !== b.bands) slopes.push((a.seconds - b.seconds) / (a.bands - b.bands));
    }
    const typical = median(recent.map((m) => m.seconds));
    const cost = slopes.length ? clamp(median(slopes), 0.0, 0.9 * median(recent.map((m) => m.seconds / m.bands))) : 0.0;
    const work = Math.max(median(recent.map((m) => m.seconds - cost * m.bands)), 0.1 * typical);
    explorer.passSecondsPerPixel = typical / Math.max(pixels, 1);
    explorer.workSecondsPerPixel = work / Math.max(pixels, 1);
}

function measurePreview(explorer, pixels, seconds) {
    const spp = seconds / Math.max(pixels, 1);
    explorer.previewSecondsPerPixel = explorer.previewSecondsPerPixel === null ? spp : 0.7 * explorer.previewSecondsPerPixel + 0.3 * spp;
}

/** A quick frame while moving: fewer pixels, stretched over the canvas. */
async function preview(explorer) {
    const r = explorer.renderer;
    const [width, height] = explorer.size;
    const scene = explorer.scene, camera = explorer.camera;
    const pattern = await r.pattern(scene.texture);
    r.ensureTargets(width, height);
    r.prepare(scene, explorer.tracing, 1);
    const spp = explorer.previewSecondsPerPixel ?? explorer.passSecondsPerPixel ?? 1e-6;
    const k = clamp(Math.ceil(Math.sqrt(width * height * spp / PREVIEW_SECONDS)), 1, 8);
    const w = Math.max(1, Math.ceil(width / k)), h = Math.max(1, Math.ceil(height / k));
    const start = performance.now();
    r.draw({ scene, camera, tracing: explorer.tracing, size: [w, h], output: explorer.model.outputs.color,
             framebuffer: r.targets.preview.framebuffer, viewport: [0, 0, w, h], pattern, ao: explorer.model.ao_samples.moving });
    r.blit(w, h);
    await r.fence();
    measurePreview(explorer, w * h, (performance.now() - start) / 1000);
    explorer.progress = `preview 1/${k}`;
    showProgress(explorer);
}

/** Rows of one band: about BAND_SECONDS of work, and at most MAX_BANDS bands a pass (each
 * costs a round trip to the GPU process). */
function bandRows(explorer, width, height) {
    const fewest = Math.max(1, Math.ceil(height / MAX_BANDS));
    if (explorer.workSecondsPerPixel === null) return clamp(Math.ceil(height / 4), fewest, height);
    return clamp(Math.floor(BAND_SECONDS / (explorer.workSecondsPerPixel * width)), fewest, height);
}

/** The full frame: N x N passes in bands (top first), each band waited for; false when a change cut it short. */
async function refine(explorer, version) {
    const r = explorer.renderer;
    const scene = explorer.scene, camera = explorer.camera, ssaa = explorer.ssaa, size = explorer.size.slice();
    const [width, height] = size;
    const pattern = await r.pattern(scene.texture);
    if (version !== explorer.version) return false;
    r.ensureTargets(width, height);
    r.prepare(scene, explorer.tracing, ssaa);
    const samples = ssaa * ssaa;
    // Bands (top first) keep each draw short; a few are in flight at a time, so the GPU does not
    // wait for the page, and a change is noticed within a few bands.
    // A pass is timed from the end of the one before (the GPU has the next pass's bands queued
    // behind it) to the end of its last band; only whole passes with a warm program count.
    const queue = [];
    let bands = 0;
    const start = performance.now();
    let passEnd = start;
    const settle = async () => {
        const { sync, last, warm, count } = queue.shift();
        await r.wait(sync);
        if (!last || version !== explorer.version) return;
        const now = performance.now();
        if (warm) measurePass(explorer, width * height, count, (now - passEnd) / 1000);
        passEnd = now;
    };
    const submit = async (last, warm, count) => {
        queue.push({ sync: r.sync(), last, warm, count });
        if (queue.length >= IN_FLIGHT) await settle();
        if (version === explorer.version) return true;
        r.drop(queue.map((entry) => entry.sync));
        queue.length = 0;
        return false;
    };
    const ao = aoSamples(explorer.model, ssaa);  // a still's occlusion, shared among its passes
    const pass = async (output, framebuffer, subpixel, blend, aoPass = [0, 1]) => {
        const warm = Boolean(r.raymarchProgram(scene, explorer.tracing, output).drawn);
        let count = 0;
        for (let top = height; top > 0;) {
            const rows = Math.min(bandRows(explorer, width, height), top);
            r.draw({ scene, camera, tracing: explorer.tracing, size, output, subpixel, framebuffer,
                     viewport: [0, top - rows, width, rows], pattern, blend, ao, aoPass });
            bands += 1;
            count += 1;
            top -= rows;
            if (!(await submit(top === 0, warm, count))) return false;
        }
        return true;
    };
    const finish = async () => {
        while (queue.length) await settle();
        if (version !== explorer.version) return false;
        const pass = explorer.passSecondsPerPixel === null ? null : explorer.passSecondsPerPixel * width * height * 1000;
        explorer.lastFrame = { ms: performance.now() - start, bands, samples, size, pass_ms: pass };
        return true;
    };
    if (ssaa === 1) {
        explorer.progress = "drawing";
        showProgress(explorer);
        return (await pass(explorer.model.outputs.color, null, [0.0, 0.0], null)) && finish();
    }
    r.clearSum();
    const blend = r.sampleBlend(scene.transparent, samples);
    for (let i = 0; i < samples; i += 1) {
        // Renderer.color's grid: offset ((a + 1/2) / N - 1/2, (b + 1/2) / N - 1/2).
        const a = Math.floor(i / ssaa), b = i % ssaa;
        const subpixel = [(a + 0.5) / ssaa - 0.5, (b + 0.5) / ssaa - 0.5];
        if (!(await pass(explorer.model.outputs.linear, r.targets.sum.framebuffer, subpixel, blend, [i, samples]))) return false;
        r.resolve(i + 1, samples, scene.transparent);  // the mean so far: refinement shows
        explorer.progress = `sample ${i + 1}/${samples}`;
        showProgress(explorer);
    }
    return finish();
}
