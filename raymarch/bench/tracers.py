"""``raymarch bench``: steps and frame times of every tracer on standard scenes, against the
cost floor; :mod:`.mesh` adds the meshing route (marching cubes, re-meshed every frame)."""

from __future__ import annotations

import os
import platform
import statistics
import time
from dataclasses import dataclass
from functools import partial
from typing import Any, Callable

import numpy as np

from ..gl.renderer import Renderer
from ..model.camera import Camera
from ..model.lighting import AO_SAMPLES_MOVING
from ..model.scene import Scene
from ..model.tracing import TRACERS, Tracing

#: The standard scenes of the performance table.
SCENES: dict[str, tuple[Scene, Camera]] = {
    "cell": (Scene(), Camera()),
    "tunnel": (Scene(bounds=None), Camera(eye=(0.1, 0.05, 0.02), target=(10.0, 0.6, 0.3), fov=70.0)),
    "overshoot-2.5": (Scene(surface="triple-cos", h=2.5), Camera()),
    "lame-p8": (Scene(surface="lame", p=8.0), Camera()),
}


@dataclass
class TracerResult:
    """One row of the tracer table: a tracer's steps and frame time on one scene."""
    scene: str
    tracer: str
    mean_steps: float
    mean_steps_hit: float
    p99_steps: float
    capped: float          # fraction of pixels that reached the step cap
    ms_per_frame: float
    times_floor: float     # frame time as a multiple of the floor shader's


def median_ms(action: Callable[[], Any], repeats: int) -> float:
    """Median wall time of ``action`` in milliseconds, over ``repeats`` runs after a warm-up."""
    action()  # warm-up: shader specialisation, allocations
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        action()
        times.append(time.perf_counter() - started)
    return 1000.0 * statistics.median(times)


def machine(renderer: Renderer) -> dict[str, Any]:
    """What the numbers were measured on: GL renderer, CPU model, cores, Python version."""
    model = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as handle:
            model = next((line.split(":", 1)[1].strip() for line in handle if line.startswith("model name")), model)
    except OSError:
        pass
    return {"gl_renderer": renderer.renderer_name, "cpu": model, "cores": os.cpu_count(), "python": platform.python_version()}


def bench_tracers(size: tuple[int, int], repeats: int, backend: str) -> tuple[list[TracerResult], dict[str, Any]]:
    """Steps and frame times of every tracer (and the floor shader) on the standard scenes."""
    results: list[TracerResult] = []
    with Renderer(backend=backend) as renderer:
        info = machine(renderer)
        for scene_name, (scene, camera) in SCENES.items():
            renderer.tracing = Tracing(tracer="floor")
            draw = partial(renderer.color, scene, camera, size, 1, AO_SAMPLES_MOVING)  # a moving frame
            floor_ms = median_ms(draw, repeats)
            results.append(TracerResult(scene_name, "floor", 1.0, 1.0, 1.0, 0.0, floor_ms, 1.0))
            for tracer in TRACERS:
                renderer.tracing = Tracing(tracer=tracer)
                buffers = renderer.buffers(scene, camera, size)
                steps = buffers.steps
                ms = median_ms(draw, repeats)
                hit_steps = steps[buffers.hit]
                results.append(TracerResult(
                    scene_name, tracer, float(steps.mean()), float(hit_steps.mean()) if hit_steps.size else 0.0,
                    float(np.percentile(steps, 99)), float(np.mean(steps >= renderer.tracing.max_steps)), ms, ms / floor_ms,
                ))
    return results, info


def report(results: list[TracerResult], sweep: dict[str, Any] | None, info: dict[str, Any], size: tuple[int, int]) -> str:
    """The results as Markdown tables, with the meshing comparison when there is one."""
    lines = [f"raymarch bench at {size[0]}x{size[1]} on {info['gl_renderer']} ({info['cpu']}, {info['cores']} cores)", ""]
    lines.append("| scene | tracer | mean steps | mean steps (hit pixels) | p99 steps | capped | ms/frame | x floor |")
    lines.append("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in results:
        lines.append(f"| {r.scene} | {r.tracer} | {r.mean_steps:.2f} | {r.mean_steps_hit:.2f} | {r.p99_steps:.0f} | "
                     f"{100 * r.capped:.3f}% | {r.ms_per_frame:.1f} | {r.times_floor:.2f} |")
    if sweep:
        lines += ["", f"Overshoot sweep, {sweep['frames']} frames, h from 0 to 3.5:", "",
                  "| route | ms/frame | mean distance of drawn points from the surface |", "| --- | ---: | ---: |",
                  f"| marching cubes {sweep['grid']}^3 (~{sweep['triangles_at_h1']} triangles at h = 1), "
                  f"re-meshed and drawn | {sweep['mesh_ms_per_frame']:.1f} | {sweep['mesh_depth_error']:.2e} "
                  f"(vertices {sweep['mesh_vertex_error']:.2e}) |",
                  f"| raymarch (default tracer, soft shadows and occlusion) | {sweep['raymarch_ms_per_frame']:.1f} | "
                  f"{sweep['raymarch_depth_error']:.2e} |",
                  f"| raymarch without soft shadows | {sweep['raymarch_no_shadows_ms_per_frame']:.1f} | same |",
                  "", (f"Raymarching is {sweep['speedup']:.2f} times faster per frame." if sweep["speedup"] >= 1 else
                       f"Raymarching takes {1 / sweep['speedup']:.2f} times the meshing route's time per frame.")]
    return "\n".join(lines)
