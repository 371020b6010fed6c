// raymarch's explorer: one WebGL2 context drawing what raymarch.gl.renderer.Renderer draws.

import { base64Bytes } from "./metadata.js";
import { frameUniforms, prelude, programKind, variant, withDefines } from "./model.js";


export class MissingWebGL2 extends Error {}

export const CONTEXT = { preserveDrawingBuffer: true, antialias: false, premultipliedAlpha: false, alpha: true,
                  depth: false, stencil: false, powerPreference: "high-performance" };

/** One WebGL2 context and its programs, textures and targets; draws what Renderer draws. */
export class WebRenderer {
    constructor(canvas, config) {
        const gl = canvas.getContext("webgl2", CONTEXT);
        if (!gl) throw new MissingWebGL2("this browser offers no WebGL2");
        this.gl = gl;
        this.config = config;
        this.model = config.model;
        this.programs = new Map();
        this.patterns = new Map();
        this.vao = gl.createVertexArray();
        const floatTargets = Boolean(gl.getExtension("EXT_color_buffer_float"));
        const floatBlend = floatTargets && Boolean(gl.getExtension("EXT_float_blend"));
        this.accumulation = floatBlend ? "float32" : floatTargets ? "float16" : "unorm8";
        const info = gl.getExtension("WEBGL_debug_renderer_info");
        this.name = `WebGL2 ${info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER)}`;
        this.maxSize = Math.min(gl.getParameter(gl.MAX_TEXTURE_SIZE), ...gl.getParameter(gl.MAX_VIEWPORT_DIMS));
        this.white = this._texture(1, 1, new Uint8Array([255, 255, 255, 255]));
        this.targets = null;
    }

    _texture(width, height, data) {
        const gl = this.gl;
        const texture = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, texture);
        gl.texImage2D(gl.TEXTURE_2D, 0, gl.SRGB8_ALPHA8, width, height, 0, gl.RGBA, gl.UNSIGNED_BYTE, data);
        gl.generateMipmap(gl.TEXTURE_2D);
        this._patternParameters();
        return { texture, size: width };
    }

    _patternParameters() {
        const gl = this.gl;
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
        gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    }

    /** The pattern's texture, as Renderer._texture_for makes it: sRGB texels, mipmapped. */
    pattern(name) {
        if (name === null) return Promise.resolve(this.white);
        if (!this.patterns.has(name)) this.patterns.set(name, this._loadPattern(name));
        return this.patterns.get(name);
    }

    async _loadPattern(name) {
        const entry = this.config.patterns[name];
        if (!entry) throw new Error(`unknown pattern ${name}`);
        const bytes = base64Bytes(entry.url.slice(entry.url.indexOf(",") + 1));
        // The PNG is stored flipped (raymarch.io.textures.for_gpu): its first row is t = 0.
        const bitmap = await createImageBitmap(new Blob([bytes], { type: "image/png" }),
                                               { premultiplyAlpha: "none", colorSpaceConversion: "none" });
        const gl = this.gl;
        const texture = gl.createTexture();
        gl.bindTexture(gl.TEXTURE_2D, texture);
        gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
        gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
        gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
        gl.texImage2D(gl.TEXTURE_2D, 0, gl.SRGB8_ALPHA8, gl.RGBA, gl.UNSIGNED_BYTE, bitmap);
        gl.generateMipmap(gl.TEXTURE_2D);
        this._patternParameters();
        const size = bitmap.width;
        bitmap.close();
        return { texture, size };
    }

    _compile(type, source, label) {
        const gl = this.gl;
        const shader = gl.createShader(type);
        gl.shaderSource(shader, source);
        gl.compileShader(shader);
        if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS) && !gl.isContextLost()) {
            const log = gl.getShaderInfoLog(shader);
            gl.deleteShader(shader);
            throw new Error(`${label} does not compile:\n${log}`);
        }
        return shader;
    }

    program(key, fragment) {
        if (this.programs.has(key)) return this.programs.get(key);
        const gl = this.gl;
        const vertex = this._compile(gl.VERTEX_SHADER, this.config.shaders.vertex, "fullscreen.vert");
        const frag = this._compile(gl.FRAGMENT_SHADER, fragment, key);
        const program = gl.createProgram();
        gl.attachShader(program, vertex);
        gl.attachShader(program, frag);
        gl.linkProgram(program);
        gl.deleteShader(vertex);
        gl.deleteShader(frag);
        if (!gl.getProgramParameter(program, gl.LINK_STATUS) && !gl.isContextLost()) {
            throw new Error(`${key} does not link:\n${gl.getProgramInfoLog(program)}`);
        }
        const uniforms = new Map();
        const count = gl.getProgramParameter(program, gl.ACTIVE_UNIFORMS) || 0;
        for (let i = 0; i < count; i += 1) {
            const info = gl.getActiveUniform(program, i);
            uniforms.set(info.name.replace(/\[0\]$/, ""), { location: gl.getUniformLocation(program, info.name), type: info.type });
        }
        const entry = { program, uniforms };
        this.programs.set(key, entry);
        return entry;
    }

    /** raymarch.gl.glpass.set_uniforms: every uniform the program reads, by its GLSL type. */
    setUniforms(entry, values) {
        const gl = this.gl;
        gl.useProgram(entry.program);
        for (const [name, value] of Object.entries(values)) {
            const uniform = entry.uniforms.get(name);
            if (!uniform) continue;
            const v = typeof value === "boolean" ? Number(value) : value;
            switch (uniform.type) {
                case gl.FLOAT: gl.uniform1f(uniform.location, v); break;
                case gl.FLOAT_VEC2: gl.uniform2f(uniform.location, v[0], v[1]); break;
                case gl.FLOAT_VEC3: gl.uniform3f(uniform.location, v[0], v[1], v[2]); break;
                case gl.FLOAT_VEC4: gl.uniform4f(uniform.location, v[0], v[1], v[2], v[3]); break;
                default: gl.uniform1i(uniform.location, v);
            }
        }
    }

    raymarchProgram(scene, tracing, output) {
        const defines = variant(this.model, scene, tracing, output);
        return this.program(`raymarch.frag ${JSON.stringify(defines)} ${scene.surface} ${programKind(this.model, scene)}`,
                            withDefines(this.config.shaders.fragment, defines, prelude(this.model, scene)));
    }

    /** The programs a frame of scene needs, compiled before the frame starts. */
    prepare(scene, tracing, ssaa) {
        this.raymarchProgram(scene, tracing, this.model.outputs.color);
        if (ssaa > 1) this.raymarchProgram(scene, tracing, this.model.outputs.linear);
        this.program("blit.frag", this.config.shaders.blit);
        this.program("resolve.frag", this.config.shaders.resolve);
    }

    /** Framebuffers for a picture of width x height: the sum of samples and the preview. */
    ensureTargets(width, height) {
        if (this.targets && this.targets.width === width && this.targets.height === height) return this.targets;
        const gl = this.gl;
        if (this.targets) {
            for (const t of [this.targets.sum, this.targets.preview]) { gl.deleteFramebuffer(t.framebuffer); gl.deleteTexture(t.texture); }
        }
        const formats = { float32: gl.RGBA32F, float16: gl.RGBA16F, unorm8: gl.RGBA8 };
        const make = (format, filter) => {
            const texture = gl.createTexture();
            gl.bindTexture(gl.TEXTURE_2D, texture);
            gl.texStorage2D(gl.TEXTURE_2D, 1, format, width, height);
            gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, filter);
            gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, filter);
            gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
            gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
            const framebuffer = gl.createFramebuffer();
            gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
            gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, texture, 0);
            const complete = gl.checkFramebufferStatus(gl.FRAMEBUFFER) === gl.FRAMEBUFFER_COMPLETE;
            gl.bindFramebuffer(gl.FRAMEBUFFER, null);
            return { texture, framebuffer, complete };
        };
        let sum = make(formats[this.accumulation], gl.NEAREST);
        if (!sum.complete && this.accumulation !== "unorm8") {
            gl.deleteFramebuffer(sum.framebuffer);
            gl.deleteTexture(sum.texture);
            this.accumulation = "unorm8";
            sum = make(gl.RGBA8, gl.NEAREST);
        }
        this.targets = { width, height, sum, preview: make(gl.RGBA8, gl.LINEAR) };
        return this.targets;
    }

    /** One pass of raymarch.frag over the picture of size, drawn into viewport of framebuffer. */
    draw({ scene, camera, tracing, size, output, subpixel = [0.0, 0.0], framebuffer = null, viewport, pattern, blend = null,
           ao = this.model.ao_samples.still, aoPass = [0, 1] }) {
        const gl = this.gl;
        const entry = this.raymarchProgram(scene, tracing, output);
        const uniforms = frameUniforms(this.model, scene, camera, size, tracing, output, 1, ao);
        uniforms.u_subpixel = subpixel;
        [uniforms.u_ao_pass, uniforms.u_ao_passes] = aoPass;  // this pass's share of each pixel's occlusion directions
        uniforms.u_texture_size = pattern.size;
        this.setUniforms(entry, uniforms);
        gl.activeTexture(gl.TEXTURE0);
        gl.bindTexture(gl.TEXTURE_2D, pattern.texture);
        // On the canvas an opaque scene keeps alpha 1 where rays miss (the colour pass writes coverage).
        const keepAlpha = framebuffer === null && !scene.transparent;
        if (keepAlpha) {
            gl.bindFramebuffer(gl.FRAMEBUFFER, null);
            gl.colorMask(false, false, false, true);
            gl.clearColor(0, 0, 0, 1);
            gl.enable(gl.SCISSOR_TEST);
            gl.scissor(viewport[0], viewport[1], viewport[2], viewport[3]);
            gl.clear(gl.COLOR_BUFFER_BIT);
            gl.disable(gl.SCISSOR_TEST);
            gl.colorMask(true, true, true, false);
        }
        this._run(framebuffer, viewport, blend);
        entry.drawn = true;  // later draws find it compiled (a first draw may compile it: SwiftShader does)
        if (keepAlpha) gl.colorMask(true, true, true, true);
    }

    _run(framebuffer, viewport, blend) {
        const gl = this.gl;
        gl.bindFramebuffer(gl.FRAMEBUFFER, framebuffer);
        gl.viewport(viewport[0], viewport[1], viewport[2], viewport[3]);
        if (blend) {
            gl.enable(gl.BLEND);
            gl.blendEquation(gl.FUNC_ADD);
            if (blend.constant !== undefined) gl.blendColor(0, 0, 0, blend.constant);
            gl.blendFuncSeparate(blend.rgb, gl.ONE, blend.alpha, gl.ONE);
        } else {
            gl.disable(gl.BLEND);
        }
        gl.bindVertexArray(this.vao);
        gl.drawArrays(gl.TRIANGLES, 0, 3);
        gl.bindVertexArray(null);
        gl.disable(gl.BLEND);
    }

    /** How a linear sample is added to the sum: as it is in float targets, scaled by 1/N^2 in 8 bits. */
    sampleBlend(transparent, samples) {
        const gl = this.gl;
        if (this.accumulation === "unorm8") return { rgb: gl.CONSTANT_ALPHA, alpha: gl.CONSTANT_ALPHA, constant: 1.0 / samples };
        return { rgb: transparent ? gl.SRC_ALPHA : gl.ONE, alpha: gl.ONE };
    }

    clearSum() {
        const gl = this.gl;
        gl.bindFramebuffer(gl.FRAMEBUFFER, this.targets.sum.framebuffer);
        gl.clearColor(0, 0, 0, 0);
        gl.clear(gl.COLOR_BUFFER_BIT);
        gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    }

    /** The mean of the first count of samples samples, to sRGB on the canvas. */
    resolve(count, samples, transparent) {
        const gl = this.gl;
        const entry = this.program("resolve.frag", this.config.shaders.resolve);
        const norm8 = this.accumulation === "unorm8";
        this.setUniforms(entry, { u_sum: 0, u_norm: norm8 ? samples / count : 1.0 / count,
                                  u_weighted: transparent && !norm8, u_alpha: transparent });
        gl.activeTexture(gl.TEXTURE0);
        gl.bindTexture(gl.TEXTURE_2D, this.targets.sum.texture);
        this._run(null, [0, 0, this.targets.width, this.targets.height], null);
    }

    /** The preview's first width x height texels stretched over the canvas (shaders/blit.frag). */
    blit(width, height) {
        const gl = this.gl;
        const entry = this.program("blit.frag", this.config.shaders.blit);
        this.setUniforms(entry, { u_image: 0, u_exact: false, u_target: [this.targets.width, this.targets.height],
                                  u_extent: [width, height] });
        gl.activeTexture(gl.TEXTURE0);
        gl.bindTexture(gl.TEXTURE_2D, this.targets.preview.texture);
        this._run(null, [0, 0, this.targets.width, this.targets.height], null);
    }

    /** A fence after everything asked so far. */
    sync() {
        const gl = this.gl;
        const sync = gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
        gl.flush();
        return sync;
    }

    /** Resolves once the GPU has passed sync, without blocking the page. */
    wait(sync) {
        const gl = this.gl;
        return new Promise((resolve, reject) => {
            const poll = () => {
                if (gl.isContextLost()) { reject(new Error("the WebGL context was lost")); return; }
                if (gl.clientWaitSync(sync, 0, 0) === gl.TIMEOUT_EXPIRED) { setTimeout(poll, 1); return; }
                gl.deleteSync(sync);
                resolve();
            };
            setTimeout(poll, 0);
        });
    }

    /** Resolves once the GPU has done everything asked so far. */
    fence() {
        return this.wait(this.sync());
    }

    drop(syncs) {
        for (const sync of syncs) this.gl.deleteSync(sync);
        syncs.length = 0;
    }

    /** The canvas as RGBA rows, top first. */
    pixels(width, height) {
        const gl = this.gl;
        gl.bindFramebuffer(gl.FRAMEBUFFER, null);
        const data = new Uint8Array(width * height * 4);
        gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, data);
        const rows = new Uint8Array(data.length);
        const stride = width * 4;
        for (let y = 0; y < height; y += 1) rows.set(data.subarray((height - 1 - y) * stride, (height - y) * stride), y * stride);
        return rows;
    }

    release() {
        const lose = this.gl.getExtension("WEBGL_lose_context");
        if (lose) lose.loseContext();
    }
}
