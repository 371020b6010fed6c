// raymarch's explorer: what a script, a test or the panel takes away from it. The finished frame as
// a PNG with raymarch's metadata, downloads, timings, recorded sweeps, and window.raymarch.

import { base64Bytes, bytesBase64, encodePng, pngMetadata, pyJson, pyRepr, reproduceCommand } from "./metadata.js";
import { frameUniforms, period, prelude, selfCheck, variant, withDefines } from "./model.js";
import { element } from "./panel.js";
import { recordDownload, recordFrames, sweepValue, zipStored } from "./record.js";
import { fitSize } from "./viewport.js";

/** The finished frame as a PNG (bytes) with raymarch's metadata, so `raymarch render --from-png` redraws it;
 * extra(pixels, channels) may add to raymarch:render (record.js: a frame's animation record). */
export async function screenshotBytes(explorer, extra = null) {
    await explorer.ready();
    const [width, height] = explorer.size;
    const rgba = explorer.renderer.pixels(width, height);
    const channels = explorer.scene.transparent ? 4 : 3;
    let pixels = rgba;
    if (channels === 3) {
        pixels = new Uint8Array(width * height * 3);
        for (let i = 0, j = 0; i < rgba.length; i += 4, j += 3) { pixels[j] = rgba[i]; pixels[j + 1] = rgba[i + 1]; pixels[j + 2] = rgba[i + 2]; }
    }
    const more = extra ? await extra(pixels, channels) : null;
    const text = pngMetadata(explorer.model, explorer.config.defaults, explorer.config.version, explorer.scene, explorer.camera,
                             explorer.size, explorer.ssaa, explorer.tracing, explorer.renderer.name, more);
    return encodePng(width, height, channels, pixels, text);
}

/** screenshotBytes as base64 (what a test driver can carry). */
export async function screenshot(explorer) {
    return bytesBase64(await screenshotBytes(explorer));
}

/** Saves the screenshot as a download named raymarch.png. */
export async function download(explorer, name = "raymarch.png") {
    const bytes = await screenshotBytes(explorer);
    const url = URL.createObjectURL(new Blob([bytes], { type: "image/png" }));
    const link = element("a", { href: url, download: name });
    document.body.append(link);
    link.click();
    link.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
}

/** Milliseconds of passes full-resolution single-sample passes, each waited for. */
export function benchmark(explorer, passes = 3) {
    const r = explorer.renderer;
    const [width, height] = explorer.size;
    r.ensureTargets(width, height);
    return r.pattern(explorer.scene.texture).then((pattern) => {
        r.prepare(explorer.scene, explorer.tracing, 1);
        const times = [];
        const probe = new Uint8Array(4);
        for (let i = 0; i <= passes; i += 1) {
            const start = performance.now();
            r.draw({ scene: explorer.scene, camera: explorer.camera, tracing: explorer.tracing, size: explorer.size,
                     output: explorer.model.outputs.color, viewport: [0, 0, width, height], pattern });
            r.gl.readPixels(0, 0, 1, 1, r.gl.RGBA, r.gl.UNSIGNED_BYTE, probe);
            if (i > 0) times.push(performance.now() - start);  // the first pass warms the program up
        }
        times.sort((a, b) => a - b);
        return { ms: times, median: times[Math.floor(times.length / 2)], size: explorer.size.slice(), renderer: r.name };
    });
}

/** window.raymarch in the standalone page: the explorer's script interface (docs/web.md), and
 * the port of raymarch's Python with the model tables passed in, for tests/test_web.py. */
export function scriptInterface(explorer, config) {
    return {
        explorer,
        set: (changes) => explorer.set(changes),
        state: () => explorer.state(),
        settings: () => explorer.settings(),
        ready: () => explorer.ready(),
        screenshot: () => explorer.screenshot(),
        recordFrames: async (options) => (await recordFrames(explorer, options)).map(bytesBase64),
        recordDownload: (options) => recordDownload(explorer, options),
        download: (name) => explorer.download(name),
        fragment: () => explorer.fragment(),
        copyLink: () => explorer.copyLink(),
        fullscreen: () => explorer.toggleFullscreen(),
        benchmark: (passes) => explorer.benchmark(passes),
        frameUniforms: (scene, camera, size, tracing, output) => frameUniforms(config.model, scene, camera, size, tracing, output),
        withDefines,
        pyRepr,
        pyJson: (value, ints = []) => pyJson(value, new Set(ints)),
        reproduceCommand: (scene, camera, size, ssaa, tracing) => reproduceCommand(config.model, config.defaults, scene, camera, size, ssaa, tracing),
        pngMetadata: (scene, camera, size, ssaa, tracing, renderer) => pngMetadata(config.model, config.defaults, config.version, scene, camera, size, ssaa, tracing, renderer),
        selfCheck: () => selfCheck(config),
        // The port of raymarch's Python, with the model tables passed in (tests/test_web.py).
        lib: { frameUniforms, variant, withDefines, prelude, period, pyRepr, pyJson, reproduceCommand, pngMetadata, fitSize, sweepValue,
               zipStored: (files) => bytesBase64(zipStored(files.map((f) => ({ name: f.name, bytes: base64Bytes(f.bytes) })))) },
    };
}
