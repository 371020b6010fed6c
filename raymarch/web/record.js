// Recording a parameter sweep in the explorer (docs/web.md): the frames `raymarch animate
// --param P --from A --to B --frames N` draws, as PNGs with raymarch's metadata and the frame
// record animate's PNG frames keep, a stored (uncompressed) zip of them, and a WebM where the
// browser has MediaRecorder and canvas.captureStream. panel.js, capture.js and
// metadata.js import it; page.py inlines it.

import { sweepable } from "./declared.js";

/** raymarch.model.animation.DEFAULT_FPS: what a frame records as its rate. */
export const RECORD_FPS = 25.0;
/** raymarch.model.keyframes.MAX_FRAMES is larger; a page keeps every frame in memory. */
export const MAX_RECORD_FRAMES = 2000;

// ---- CRC32 (PNG chunks, zip entries) ----------------------------------------------------------

const CRC_TABLE = (() => {
    const table = new Uint32Array(256);
    for (let n = 0; n < 256; n += 1) {
        let c = n;
        for (let k = 0; k < 8; k += 1) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
        table[n] = c >>> 0;
    }
    return table;
})();

/** The CRC-32 of PNG and zip (ISO 3309). */
export function crc32(bytes) {
    let c = 0xffffffff;
    for (let i = 0; i < bytes.length; i += 1) c = CRC_TABLE[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
    return (c ^ 0xffffffff) >>> 0;
}

// ---- the sweep, as raymarch.model.animation.Animation.values ----------------------------------

const EASINGS = { linear: (t) => t, smooth: (t) => t * t * (3.0 - 2.0 * t) };

/** Frame index's value of a sweep from start to stop over frames frames: Animation.phase (k/(N-1),
 * 0 for one frame), keyframes.ease (clamped) and keyframes.lerp (exactly stop at t = 1, kept
 * between the ends), the same double arithmetic as Python's. */
export function sweepValue(start, stop, index, frames, easing = "linear") {
    const phase = frames <= 1 ? 0.0 : index / (frames - 1);
    const t = EASINGS[easing](Math.min(Math.max(phase, 0.0), 1.0));
    if (t >= 1.0) return stop;
    const value = start + (stop - start) * t;
    return Math.min(Math.max(value, Math.min(start, stop)), Math.max(start, stop));
}

/** raymarch.io.encoders.frame_name: frame_00042.png, wider past 100000 frames. */
export function frameName(index, total) {
    const width = Math.max(5, String(Math.max(total - 1, 0)).length);
    return `frame_${String(index).padStart(width, "0")}.png`;
}

/** recordFrames' options checked as `raymarch animate` checks them: {param, from, to, frames, ease}. */
export function checkSweep(model, surface, options) {
    const o = options || {};
    const param = o.param;
    const names = sweepable(model);  // raymarch.model.animation.SWEEPABLE less the section plane
    if (typeof param !== "string" || !names.includes(param)) {
        throw new Error(`--param: unknown parameter ${JSON.stringify(param)}; choose one of ${names.join(", ")}`);
    }
    const reads = model.surfaces[surface].parameters;
    if (Object.hasOwn(model.parameters, param) && !reads.includes(param)) {
        throw new Error(`--param: the ${surface} surface does not read ${param}; it reads ${reads.join(", ")}`);
    }
    const ends = { from: Number(o.from), to: Number(o.to) };
    for (const [option, value] of Object.entries(ends)) {
        if (typeof o[option] === "boolean" || o[option] === null || o[option] === "" || !Number.isFinite(value)) {
            throw new Error(`--${option}: ${param} = ${o[option]} cannot be swept; give a finite value`);
        }
    }
    const frames = o.frames;
    if (!Number.isInteger(frames) || frames < 1 || frames > MAX_RECORD_FRAMES) {
        throw new Error(`--frames: ${frames} is outside 1..${MAX_RECORD_FRAMES}`);
    }
    const easing = o.ease === undefined ? "linear" : o.ease;
    if (!Object.hasOwn(EASINGS, easing)) throw new Error(`--ease: ${easing} is not one of linear, smooth`);
    return { param, start: ends.from, stop: ends.to, frames, easing };
}

/** raymarch.io.png.pixel_digest: sha256 of the numpy shape's text and the bytes, 16 hex digits
 * (null where the page has no crypto.subtle, outside a secure context). */
async function pixelDigest(pixels, width, height, channels) {
    if (!(globalThis.crypto && crypto.subtle)) return null;
    const head = new TextEncoder().encode(`(${height}, ${width}, ${channels})`);
    const data = new Uint8Array(head.length + pixels.length);
    data.set(head);
    data.set(pixels, head.length);
    const hash = new Uint8Array(await crypto.subtle.digest("SHA-256", data));
    return Array.from(hash.subarray(0, 8), (b) => b.toString(16).padStart(2, "0")).join("");
}

/** What a frame of `raymarch animate -o FOLDER` adds to raymarch:render (FolderSink.prepare):
 * frame, frames, fps and the animation record of raymarch.io.encoders.frame_record (without
 * its id, a hash of Python's dataclasses). */
export async function frameExtra(index, total, size, ssaa, tracing, pixels, channels) {
    const animation = { frame: index, frames: total, size: [size[0], size[1]], ssaa,
                        tracing: { tracer: tracing.tracer, max_steps: tracing.max_steps, refine_steps: tracing.refine_steps,
                                   tolerance: tracing.tolerance === undefined ? null : tracing.tolerance } };
    const digest = await pixelDigest(pixels, size[0], size[1], channels);
    if (digest !== null) animation.pixels = digest;
    return { frame: index, frames: total, fps: RECORD_FPS, animation };
}

// ---- recording --------------------------------------------------------------------------------

/** The frames of a sweep drawn by explorer (its set, ready and screenshotBytes(extra)), as PNG
 * bytes; the view, size and ssaa are given back afterwards. options: {param, from, to, frames,
 * size?, ssaa?, ease?}; onFrame(index, bytes) is called as each frame is finished. */
export async function recordFrames(explorer, options, onFrame = null) {
    const sweep = checkSweep(explorer.model, explorer.scene.surface, options);
    const before = { ...explorer.state(), size: explorer.size.slice(), ssaa: explorer.ssaa };
    const first = {};
    if (options.size !== undefined) first.size = options.size;
    if (options.ssaa !== undefined) first.ssaa = options.ssaa;
    const frames = [];
    try {
        for (let index = 0; index < sweep.frames; index += 1) {
            const value = sweepValue(sweep.start, sweep.stop, index, sweep.frames, sweep.easing);
            // size and ssaa with every frame (a page fitting its window would refit a frame without), not
            // given to the fitter as the page's fixed size (fitted): the recording's own.
            explorer.set({ ...first, [sweep.param]: value }, { fitted: true });
            await explorer.ready();
            const bytes = await explorer.screenshotBytes((pixels, channels) =>
                frameExtra(index, sweep.frames, explorer.size, explorer.ssaa, explorer.tracing, pixels, channels));
            frames.push(bytes);
            if (onFrame) await onFrame(index, bytes);
        }
    } finally {
        const back = { scene: before.scene, camera: before.camera, ssaa: before.ssaa };
        if (first.size !== undefined) back.size = before.size;
        explorer.set(back, { fitted: true });
    }
    return frames;
}

// ---- a stored zip -----------------------------------------------------------------------------

/** A zip of [{name, bytes}] with every entry stored (method 0): local headers, the data, the
 * central directory and its end record (APPNOTE 4.3; no zip64, so at most 4 GiB and 65535 files). */
export function zipStored(files) {
    const encoder = new TextEncoder();
    const parts = [], central = [];
    let offset = 0;
    const now = new Date();
    const time = (now.getHours() << 11) | (now.getMinutes() << 5) | (now.getSeconds() >> 1);
    const date = ((Math.max(now.getFullYear(), 1980) - 1980) << 9) | ((now.getMonth() + 1) << 5) | now.getDate();
    for (const file of files) {
        const name = encoder.encode(file.name);
        const crc = crc32(file.bytes), size = file.bytes.length;
        const local = new DataView(new ArrayBuffer(30));
        local.setUint32(0, 0x04034b50, true);
        local.setUint16(4, 20, true);           // version needed: 2.0
        local.setUint16(6, 0x0800, true);       // names are UTF-8
        local.setUint16(8, 0, true);            // stored
        local.setUint16(10, time, true);
        local.setUint16(12, date, true);
        local.setUint32(14, crc, true);
        local.setUint32(18, size, true);
        local.setUint32(22, size, true);
        local.setUint16(26, name.length, true);
        local.setUint16(28, 0, true);
        const entry = new DataView(new ArrayBuffer(46));
        entry.setUint32(0, 0x02014b50, true);
        entry.setUint16(4, 20, true);           // made by: 2.0 (MS-DOS attributes)
        entry.setUint16(6, 20, true);
        entry.setUint16(8, 0x0800, true);
        entry.setUint16(10, 0, true);
        entry.setUint16(12, time, true);
        entry.setUint16(14, date, true);
        entry.setUint32(16, crc, true);
        entry.setUint32(20, size, true);
        entry.setUint32(24, size, true);
        entry.setUint16(28, name.length, true);
        entry.setUint32(42, offset, true);      // where its local header is (comment, disk, attributes: 0)
        parts.push(new Uint8Array(local.buffer), name, file.bytes);
        central.push(new Uint8Array(entry.buffer), name);
        offset += 30 + name.length + size;
    }
    const directory = central.reduce((n, p) => n + p.length, 0);
    const end = new DataView(new ArrayBuffer(22));
    end.setUint32(0, 0x06054b50, true);
    end.setUint16(8, files.length, true);
    end.setUint16(10, files.length, true);
    end.setUint32(12, directory, true);
    end.setUint32(16, offset, true);
    const all = [...parts, ...central, new Uint8Array(end.buffer)];
    const out = new Uint8Array(all.reduce((n, p) => n + p.length, 0));
    let at = 0;
    for (const part of all) { out.set(part, at); at += part.length; }
    return out;
}

// ---- WebM -------------------------------------------------------------------------------------

/** The WebM type this browser's MediaRecorder writes from a canvas, or null (no MediaRecorder,
 * no canvas.captureStream, no WebM). */
export function webmType(canvas) {
    if (typeof MediaRecorder === "undefined" || !canvas || typeof canvas.captureStream !== "function") return null;
    for (const type of ["video/webm;codecs=vp9", "video/webm;codecs=vp8", "video/webm"]) {
        if (MediaRecorder.isTypeSupported(type)) return type;
    }
    return null;
}

/** A WebM recorder of the canvas that takes a frame when asked (captureStream(0), requestFrame),
 * or null where the browser has none. frame() after each finished frame, then stop() resolves
 * with the Blob. Frames are timed by the wall clock: each is held 1/fps s. */
export function webmRecorder(canvas, fps = RECORD_FPS) {
    const type = webmType(canvas);
    if (type === null) return null;
    let stream, recorder;
    try {
        stream = canvas.captureStream(0);
        recorder = new MediaRecorder(stream, { mimeType: type });
    } catch (error) {
        return null;
    }
    const chunks = [];
    recorder.ondataavailable = (event) => { if (event.data && event.data.size) chunks.push(event.data); };
    recorder.start();
    const track = stream.getVideoTracks()[0];
    const hold = () => new Promise((resolve) => setTimeout(resolve, 1000 / fps));
    return {
        type,
        async frame() {
            if (track && typeof track.requestFrame === "function") track.requestFrame();
            await hold();
        },
        stop() {
            return new Promise((resolve) => {
                recorder.onstop = () => { stream.getTracks().forEach((t) => t.stop()); resolve(new Blob(chunks, { type: "video/webm" })); };
                recorder.stop();
            });
        },
    };
}

function save(blob, name) {
    const url = URL.createObjectURL(blob);
    const link = document.createElement("a");
    link.href = url;
    link.download = name;
    document.body.append(link);
    link.click();
    link.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
}

/** Records the sweep and downloads raymarch-frames.zip (frame_00000.png ... as animate names
 * them) and, where the browser can, raymarch.webm. Resolves with {frames, webm}. */
export async function recordDownload(explorer, options) {
    checkSweep(explorer.model, explorer.scene.surface, options);
    const video = options.webm === false ? null : webmRecorder(explorer.canvas);
    let frames;
    try {
        frames = await recordFrames(explorer, options, video ? () => video.frame() : null);
    } catch (error) {
        if (video) await video.stop();
        throw error;
    }
    save(new Blob([zipStored(frames.map((bytes, i) => ({ name: frameName(i, frames.length), bytes })))], { type: "application/zip" }),
         "raymarch-frames.zip");
    let webm = false;
    if (video) {
        const blob = await video.stop();
        if (blob.size) { save(blob, "raymarch.webm"); webm = true; }
    }
    return { frames: frames.length, webm };
}

// ---- the panel's control ----------------------------------------------------------------------

function make(tag, properties) {
    const node = document.createElement(tag);
    for (const [key, value] of Object.entries(properties)) {
        if (key === "text") node.textContent = value;
        else if (key === "className") node.className = value;
        else node.setAttribute(key, value);
    }
    return node;
}

/** The panel's record row: the parameter, its ends, the number of frames and a button that
 * downloads the frames (zip) and a WebM. report(message) says a refusal in the panel. */
export function recordControl(explorer, report) {
    const box = make("div", { className: "rm-record" });
    const param = make("select", { name: "record-param", "aria-label": "parameter to sweep" });
    for (const name of sweepable(explorer.model)) param.append(make("option", { value: name, text: name }));
    const number = (name, value, label) => make("input", { type: "text", name, value, className: "rm-value", size: "5", "aria-label": label });
    const start = number("record-from", "-0.5", "sweep from");
    const stop = number("record-to", "0.5", "sweep to");
    const frames = number("record-frames", "25", "frames");
    const button = make("button", { type: "button", name: "record", className: "rm-record-button", text: "record",
                                    title: "the sweep's frames as a zip of PNGs, and a WebM where the browser can" });
    button.addEventListener("click", async () => {
        button.disabled = true;
        try {
            await recordDownload(explorer, { param: param.value, from: Number(start.value), to: Number(stop.value),
                                             frames: Number(frames.value) });
        } catch (error) {
            report(`record: ${error.message}`);
        } finally {
            button.disabled = false;
        }
    });
    box.append(param, start, stop, frames, button);
    return box;
}
