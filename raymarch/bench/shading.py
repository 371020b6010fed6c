"""What shading costs beside tracing, and how the nodal engine steps: two tables of ``raymarch bench``."""

from __future__ import annotations

import random
from dataclasses import dataclass
from functools import partial

import numpy as np

from ..gl.renderer import Renderer
from ..model.camera import Camera
from ..model.lighting import AO_SAMPLES_MOVING, AO_SAMPLES_STILL
from ..model.nodal import BUILTINS
from ..model.scene import Scene
from .tracers import SCENES, median_ms


@dataclass
class ShadingResult:
    """One scene's frame times: tracing alone, shaded, and shaded without shadows (moving frames,
    with few directions of occlusion), and shaded as a still (AO_SAMPLES_STILL directions)."""
    scene: str
    trace_ms: float
    shaded_ms: float
    no_shadows_ms: float
    still_ms: float


@dataclass
class NodalResult:
    """How the default tracer steps on one trigonometric-polynomial surface."""
    surface: str
    terms: int
    mean_steps: float
    p99_steps: float
    capped: float
    median_depth_error: float  # |f - c| / (|grad f| depth) at the hits, relative


def random_formula(terms: int = 20, seed: int = 20261215) -> str:
    """A reproducible formula of ``terms`` cosines of small integer frequencies with phases."""
    rng = random.Random(seed)
    parts: list[str] = []
    seen: set[tuple[int, ...]] = {(1, 0, 0), (0, 1, 0), (0, 0, 1)}  # the cos x + cos y + cos z tail's
    while len(parts) < terms:
        w = [rng.randint(-2, 2) for _ in range(3)]
        canonical = tuple(w) if next((k for k in w if k), 0) > 0 else tuple(-k for k in w)
        if not any(w) or canonical in seen:
            continue  # distinct frequencies, so the normal form keeps every term
        seen.add(canonical)
        linear = " + ".join(f"{k}{axis}" for k, axis in zip(w, "xyz") if k).replace("+ -", "- ")
        parts.append(f"{rng.uniform(0.2, 1.0):.3f} cos({linear} + {rng.uniform(-3.0, 3.0):.3f})")
    return " + ".join(parts) + " + cos x + cos y + cos z"


def bench_shading(size: tuple[int, int], repeats: int, backend: str) -> list[ShadingResult]:
    """Trace-only and shaded frame times of the standard scenes, default tracer: moving frames,
    and a still's (one sample per pixel, all its occlusion directions)."""
    results = []
    with Renderer(backend=backend) as renderer:
        for name, (scene, camera) in SCENES.items():
            trace = median_ms(partial(renderer.render, scene, camera, size, "depth"), repeats)
            shaded = median_ms(partial(renderer.color, scene, camera, size, 1, AO_SAMPLES_MOVING), repeats)
            plain = median_ms(partial(renderer.color, scene.replace(shadows=False), camera, size, 1, AO_SAMPLES_MOVING),
                              repeats)
            still = median_ms(partial(renderer.color, scene, camera, size, 1), repeats)
            results.append(ShadingResult(name, trace, shaded, plain, still))
    return results


def bench_nodal(size: tuple[int, int], backend: str) -> list[NodalResult]:
    """Steps of the default tracer on every built-in nodal surface at its standard level and on
    a random 20-term formula, and how far the hits lie from the surface (float64)."""
    scenes = [Scene(surface=name, c=nodal.standard_level) for name, nodal in BUILTINS.items() if name != "schwarz"]
    scenes.append(Scene(surface="formula", formula=random_formula()))
    camera = Camera()
    results = []
    with Renderer(backend=backend) as renderer:
        directions = camera.ray_directions(size)
        for scene in scenes:
            poly = scene.poly()
            assert poly is not None
            buffers = renderer.buffers(scene, camera, size)
            hit = buffers.hit
            points = np.asarray(camera.eye) + buffers.depth[hit][:, None].astype(np.float64) * directions[hit]
            gradient = np.linalg.norm(poly.gradient(points), axis=-1)
            error = np.abs(poly.value(points) - scene.c) / np.maximum(gradient, 1e-12) / buffers.depth[hit]
            steps = buffers.steps
            results.append(NodalResult(scene.surface if scene.formula is None else "formula (20 terms)", len(poly),
                                       float(steps.mean()), float(np.percentile(steps, 99)),
                                       float(np.mean(steps >= renderer.tracing.max_steps)),
                                       float(np.median(error)) if error.size else 0.0))
    return results


def report_shading(shading: list[ShadingResult], nodal: list[NodalResult]) -> str:
    """Both tables as Markdown."""
    lines = ["", f"Shading beside tracing (default tracer; moving frames take {AO_SAMPLES_MOVING} directions of "
             f"occlusion a pixel, a still {AO_SAMPLES_STILL}):", "",
             "| scene | trace only ms | shaded ms | shaded, no shadows ms | shading share | still ms |",
             "| --- | ---: | ---: | ---: | ---: | ---: |"]
    for r in shading:
        lines.append(f"| {r.scene} | {r.trace_ms:.1f} | {r.shaded_ms:.1f} | {r.no_shadows_ms:.1f} | "
                     f"{100 * (1 - r.trace_ms / r.shaded_ms):.0f}% | {r.still_ms:.1f} |")
    lines += ["", "Nodal surfaces (default tracer, standard level, one cell):", "",
              "| surface | terms | mean steps | p99 steps | capped | median depth error |",
              "| --- | ---: | ---: | ---: | ---: | ---: |"]
    for n in nodal:
        lines.append(f"| {n.surface} | {n.terms} | {n.mean_steps:.2f} | {n.p99_steps:.0f} | {100 * n.capped:.3f}% | "
                     f"{n.median_depth_error:.1e} |")
    return "\n".join(lines)
