// raymarch's explorer: what Explorer.set accepts. Render's options read one by one, then the
// checks of Scene.__post_init__ that a change can break, and where a pattern may be worn.

import { OptionError, checkBounds, checkBox, checkDeclared, checkLight, checkParameter, parseSize, toBackground, toColor, toFinite, toNumber,
         toVector } from "./checks.js";
import { capped, declaration, declared } from "./declared.js";
import { clipBox, period } from "./model.js";
import { TAU, clamp, has } from "./vec.js";

/** The names set takes: the declared scene and camera fields, then the rest of render's options it takes. */
export function optionNames(model) {
    return [...declared(model, "scene"), ...declared(model, "camera")].map((param) => param.name)
        .concat(["background", "size", "ssaa", "scene", "camera"]);
}

/** What changes (render's option names, - or _) make of the explorer's scene, camera, size, ssaa
 * and wanted pattern, each value checked on its own (checkScene checks the scene's together):
 * a declared field by its spec, those whose checks are not in specs (a level's range, the bounds,
 * the light's direction, colours, a pattern's name, the camera) as Python checks them;
 * given: the names given. The explorer is left as it is. */
export function readChanges(explorer, changes) {
    const model = explorer.model;
    const scene = { ...explorer.scene };
    const camera = { ...explorer.camera };
    let size = explorer.size, ssaa = explorer.ssaa, wanted = explorer.wantedTexture;
    const given = new Set();
    const apply = (rawKey, value) => {
        const key = rawKey.replace(/-/g, "_");
        given.add(key);
        const param = declaration(model, "scene", key);
        if (key === "scene" || key === "camera") {
            if (value === null || typeof value !== "object") throw new OptionError(key, "is not a table of fields");
            for (const [k, v] of Object.entries(value)) apply(k, v);
        } else if (key === "surface") {
            if (!has(model.surfaces, value)) throw new OptionError("surface", `unknown surface ${JSON.stringify(value)}; choose one of ${Object.keys(model.surfaces).join(", ")}`);
            scene.surface = value;
        } else if (has(model.parameters, key)) {
            scene[key] = key === "c" ? toNumber("c", value) : checkParameter(model.parameters[key], value);
            const fixed = has(model.fixed, key) ? model.fixed[key] : undefined;
            if (fixed !== undefined && scene[key] !== fixed) {
                throw new OptionError(key, `this page draws ${key} = ${fixed} only: the surfaces' GLSL is written with it ` +
                                           `(raymarch export-html --${key} ...)`);
            }
        } else if (key === "bounds") {
            scene.bounds = checkBounds(value, model.limits);
        } else if (key === "box") {
            scene.box = checkBox(value, model.limits);
        } else if (key === "texture") {
            const text = value === null ? "none" : String(value);
            if (text.toLowerCase() === "none" || text === "") wanted = null;
            else if (has(explorer.config.patterns, text)) wanted = text;
            else throw new OptionError("texture", `${JSON.stringify(text)} is not one of this page's patterns (${Object.keys(explorer.config.patterns).join(", ")})`);
        } else if (key === "color_range") {
            if (value === null || value === "none" || value === "") { scene.color_range = null; return; }
            const items = typeof value === "string" ? value.split(",") : value;
            if (!Array.isArray(items) || items.length !== 2) throw new OptionError("color_range", `${JSON.stringify(value)} is not LOW,HIGH`);
            const range = items.map((x) => toFinite("color_range", x));
            if (!(range[0] < range[1])) throw new OptionError("color_range", `${range} is not LOW,HIGH with LOW < HIGH`);
            scene.color_range = range;
        } else if (key === "formula") {
            const own = model.surfaces.formula ? model.surfaces.formula.formula : null;
            if (value !== null && value !== own) throw new OptionError("formula", "this page draws only the formula it was written with (raymarch export-html --formula ...)");
        } else if (key === "light") {
            scene.light = checkLight(value);
        } else if (param !== undefined && (param.kind === "color" || param.kind === "background")) {
            scene[key] = toColor(key, value);
        } else if (param !== undefined) {
            scene[key] = checkDeclared(param, value);
        } else if (key === "background") {
            if (String(value).trim().toLowerCase() === "transparent") scene.transparent = true;
            else { [scene.sky_top, scene.sky_bottom] = toBackground(value); scene.transparent = false; }
        } else if (declaration(model, "camera", key) !== undefined) {  // Camera checks its own (checkCamera, together)
            camera[key] = declaration(model, "camera", key).kind === "vector" ? toVector(key, value, model.limits) : toFinite(key, value);
        } else if (key === "size") {
            size = parseSize(value);
        } else if (key === "ssaa") {
            const n = toNumber("ssaa", value);
            if (!Number.isInteger(n) || n < 1 || n > model.max_ssaa) throw new OptionError("ssaa", `${value} is outside 1..${model.max_ssaa}`);
            ssaa = n;
        } else {
            throw new OptionError(key, `unknown option; known: ${optionNames(model).join(", ")}`);
        }
    };
    for (const [key, value] of Object.entries(changes || {})) apply(key, value);
    // raymarch.cli.options.scene_and_camera: a box given replaces the cube (with bounds given too, checkScene
    // refuses any but cell), and a cube given replaces the box.
    if (given.has("box") && scene.box !== null) {
        if (!given.has("bounds")) scene.bounds = "cell";
    } else if (given.has("bounds")) {
        scene.box = null;
    }
    return { scene, camera, size, ssaa, wanted, given };
}

/** Scene.__post_init__'s checks that a change can break; a new surface takes the level into its range. */
export function checkScene(model, scene, given) {
    const facts = model.surfaces[scene.surface];
    const level = facts.level;
    if (!given.has("c") && given.has("surface")) scene.c = clamp(scene.c, level.low, level.high);
    scene.c = checkParameter(level, scene.c);
    scene.formula = facts.formula;
    if (capped(model, scene) && !facts.solids) {
        if (given.has("thickness") || given.has("solid")) {
            throw new OptionError(given.has("thickness") ? "thickness" : "solid",
                                  `sheets and solids are drawn for ${surfacesWhere(model, "solids")}, not ${scene.surface}`);
        }
        scene.thickness = 0.0;  // a new surface without sheets draws the bare surface
        scene.solid = null;
    }
    if (scene.thickness > 0.0 && scene.solid !== null) {
        throw new OptionError("solid", "a sheet (--thickness) is already a solid; give one of --thickness and --solid");
    }
    if (scene.color_by === "true-distance" && !facts.true_distance) {
        if (given.has("color_by")) {
            throw new OptionError("color_by", `true-distance needs a sham with a known true surface (${surfacesWhere(model, "true_distance")}), not ${scene.surface}`);
        }
        scene.color_by = "side";
    }
    if (model.curvature_colors.includes(scene.color_by) && !facts.curvatures) {
        if (given.has("color_by")) throw new OptionError("color_by", `curvatures are exact for ${surfacesWhere(model, "curvatures")}, not ${scene.surface}`);
        scene.color_by = "side";
    }
    if (scene.box !== null && scene.box !== undefined && scene.bounds !== "cell") {
        throw new OptionError("box", "give one of --box and --bounds: the box replaces the cube");
    }
    if (scene.color_by !== "side" && scene.color_range === null) {
        // raymarch.model.polys.default_color_range for x, y and z; curvatures and distances need sampling in Python.
        if (model.curvature_colors.includes(scene.color_by) || scene.color_by === "true-distance") {
            throw new OptionError("color_range", `give LOW,HIGH for --color-by ${scene.color_by} (raymarch export-html finds it)`);
        }
        const box = clipBox(model, scene);
        const axis = ["x", "y", "z"].indexOf(scene.color_by);
        if (box !== null && axis >= 0) {
            scene.color_range = [box[0][axis], box[1][axis]];  // the box's extent on that axis
        } else {
            const half = box !== null ? Math.max(...box.flat().map(Math.abs)) : (period(model, scene) || TAU) / 2.0;
            scene.color_range = [-half, half];
        }
    }
}

/** The surfaces that have fact (solids, curvatures, true_distance, textured), for refusals. */
export function surfacesWhere(model, fact) {
    return Object.keys(model.surfaces).filter((name) => model.surfaces[name][fact]).join(", ");
}

/** The pattern the scene may wear (raymarch.model.nodal.check_tiling): where the fold draws the {4,6} tiling. */
export function allowedTexture(model, scene, wanted) {
    if (wanted === null || !model.surfaces[scene.surface].textured || capped(model, scene)) return null;
    if (scene.surface === "triple-cos" && !(scene.s === 1.0 && scene.h > 0.0 && scene.h < 2.0)) return null;
    if (scene.surface === "schwarz" && !(Math.abs(scene.c) < 1.0)) return null;
    return wanted;
}
