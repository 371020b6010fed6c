"""``raymarch bench``: steps and frame times of every tracer on standard scenes, against the
cost floor and against the meshing route (marching cubes, re-meshed every frame)."""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import time
from dataclasses import asdict, dataclass
from typing import Any, Callable

import moderngl
import numpy as np

from ..gl.renderer import Renderer
from ..model.camera import Camera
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
    scene: str
    tracer: str
    mean_steps: float
    mean_steps_hit: float
    p99_steps: float
    capped: float          # fraction of pixels that reached the step cap
    ms_per_frame: float
    times_floor: float     # frame time as a multiple of the floor shader's


def median_ms(action: Callable[[], Any], repeats: int) -> float:
    action()  # warm-up: shader specialisation, allocations
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        action()
        times.append(time.perf_counter() - started)
    return 1000.0 * statistics.median(times)


def machine(renderer: Renderer) -> dict[str, Any]:
    model = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as handle:
            model = next((line.split(":", 1)[1].strip() for line in handle if line.startswith("model name")), model)
    except OSError:
        pass
    return {"gl_renderer": renderer.renderer_name, "cpu": model, "cores": os.cpu_count(), "python": platform.python_version()}


def bench_tracers(size: tuple[int, int], repeats: int, backend: str) -> tuple[list[TracerResult], dict[str, Any]]:
    results: list[TracerResult] = []
    with Renderer(backend=backend) as renderer:
        info = machine(renderer)
        for scene_name, (scene, camera) in SCENES.items():
            renderer.tracing = Tracing(tracer="floor")
            floor_ms = median_ms(lambda: renderer.render(scene, camera, size), repeats)
            results.append(TracerResult(scene_name, "floor", 1.0, 1.0, 1.0, 0.0, floor_ms, 1.0))
            for tracer in TRACERS:
                renderer.tracing = Tracing(tracer=tracer)
                buffers = renderer.buffers(scene, camera, size)
                steps = buffers.steps
                ms = median_ms(lambda: renderer.render(scene, camera, size), repeats)
                hit_steps = steps[buffers.hit]
                results.append(TracerResult(
                    scene_name, tracer, float(steps.mean()), float(hit_steps.mean()) if hit_steps.size else 0.0,
                    float(np.percentile(steps, 99)), float(np.mean(steps >= renderer.tracing.max_steps)), ms, ms / floor_ms,
                ))
    return results, info


# -- the meshing route --------------------------------------------------------------------------
_MESH_VERTEX = """
#version 330 core
uniform mat4 u_view_projection;
in vec3 in_position;
in vec3 in_normal;
out vec3 v_position;
out vec3 v_normal;
void main() {
    v_position = in_position;
    v_normal = in_normal;
    gl_Position = u_view_projection * vec4(in_position, 1.0);
}
"""
_MESH_FRAGMENT = """
#version 330 core
uniform vec3 u_eye;
uniform vec3 u_light_dir;
in vec3 v_position;
in vec3 v_normal;
layout(location = 0) out vec4 color;
layout(location = 1) out vec4 distance;
void main() {
    vec3 n = normalize(v_normal);
    vec3 to_eye = normalize(u_eye - v_position);
    if (dot(n, to_eye) < 0.0) n = -n;
    float light = 0.2 + 0.8 * max(dot(n, u_light_dir), 0.0);
    color = vec4(vec3(0.8, 0.5, 0.2) * light, 1.0);
    distance = vec4(length(v_position - u_eye), 1.0, 0.0, 0.0);
}
"""


def view_projection(camera: Camera, size: tuple[int, int], near: float = 0.05, far: float = 100.0) -> np.ndarray:
    forward, right, up = camera.basis()
    eye = np.asarray(camera.eye, dtype=np.float64)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = right, up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    f = 1.0 / camera.tan_half_fov()
    aspect = size[0] / size[1]
    projection = np.zeros((4, 4))
    projection[0, 0], projection[1, 1] = f / aspect, f
    projection[2, 2], projection[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
    projection[3, 2] = -1.0
    return projection @ view


def triple_cos_overshoot(points: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """f and grad f of the overshoot surface (s = 1, r = pi) in float64, for error measurement."""
    value = np.cos(points).sum(axis=-1) - (1.0 - h)
    return value, -np.sin(points)


def distance_to_surface(points: np.ndarray, h: float) -> np.ndarray:
    """First-order distance |f| / |grad f|, after two Newton steps towards the surface."""
    p = np.array(points, dtype=np.float64)
    start = p.copy()
    for _ in range(2):
        value, grad = triple_cos_overshoot(p, h)
        p -= (value / np.maximum(np.sum(grad * grad, axis=-1), 1e-12))[:, None] * grad
    return np.linalg.norm(p - start, axis=-1)


class MeshRoute:
    """What a user without a raymarcher does: marching cubes per frame, then a rasterised draw."""

    def __init__(self, renderer: Renderer, size: tuple[int, int], resolution: int) -> None:
        from skimage.measure import marching_cubes  # benchmark extra: pip install raymarch[bench]

        self.marching_cubes = marching_cubes
        self.ctx = renderer.ctx
        self.size = size
        self.axis = np.linspace(-math.pi, math.pi, resolution)
        grid = np.meshgrid(self.axis, self.axis, self.axis, indexing="ij")
        self.cosines = np.cos(grid[0]) + np.cos(grid[1]) + np.cos(grid[2])
        with renderer.current():
            self.program = self.ctx.program(vertex_shader=_MESH_VERTEX, fragment_shader=_MESH_FRAGMENT)
            self.color = self.ctx.texture(size, 4)
            self.distance = self.ctx.texture(size, 4, dtype="f4")
            self.depth = self.ctx.depth_renderbuffer(size)
            self.fbo = self.ctx.framebuffer([self.color, self.distance], self.depth)
        self.buffer: moderngl.Buffer | None = None
        self.vao: moderngl.VertexArray | None = None
        self.triangles = 0

    def mesh(self, h: float) -> np.ndarray:
        level = 1.0 - h
        if not (self.cosines.min() < level < self.cosines.max()):
            return np.zeros((0, 3))
        vertices, faces, normals, _ = self.marching_cubes(self.cosines, level, spacing=(self.axis[1] - self.axis[0],) * 3)
        vertices = vertices + self.axis[0]
        data = np.hstack([vertices[faces].reshape(-1, 3), -normals[faces].reshape(-1, 3)]).astype("f4")
        self.triangles = len(faces)
        if self.buffer is None or self.buffer.size < data.nbytes:
            if self.buffer is not None:
                self.vao.release()
                self.buffer.release()
            self.buffer = self.ctx.buffer(reserve=max(data.nbytes, 1 << 20))
            self.vao = self.ctx.vertex_array(self.program, [(self.buffer, "3f 3f", "in_position", "in_normal")])
        self.buffer.write(data)
        return vertices

    def frame(self, h: float, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
        """Re-mesh, draw, read back: the colour and the distance from the eye (inf on a miss)."""
        vertices = self.mesh(h)
        self.fbo.use()
        self.fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        self.ctx.enable(moderngl.DEPTH_TEST)
        forward, right, up = camera.basis()
        light = -0.55 * forward + 0.45 * right + 0.70 * up
        self.program["u_view_projection"].write(view_projection(camera, self.size).T.astype("f4").tobytes())
        self.program["u_eye"].value = tuple(camera.eye)
        self.program["u_light_dir"].value = tuple(light / np.linalg.norm(light))
        if len(vertices):
            self.vao.render(moderngl.TRIANGLES, vertices=3 * self.triangles)
        self.ctx.disable(moderngl.DEPTH_TEST)
        color = np.frombuffer(self.fbo.read(components=4, attachment=0), np.uint8)
        raw = np.frombuffer(self.fbo.read(components=4, attachment=1, dtype="f4"), np.float32).reshape(self.size[1], self.size[0], 4)
        distance = np.where(raw[..., 1] > 0.5, raw[..., 0], np.inf)[::-1]
        return color, distance

    def release(self) -> None:
        for resource in (self.vao, self.buffer, self.fbo, self.color, self.distance, self.depth, self.program):
            if resource is not None:
                resource.release()


def hit_point_error(camera: Camera, depth: np.ndarray, h: float) -> float:
    """Mean distance from the true surface of the points the depth buffer puts on it."""
    dirs = camera.ray_directions((depth.shape[1], depth.shape[0]))
    hit = np.isfinite(depth)
    points = np.asarray(camera.eye) + depth[hit][:, None].astype(np.float64) * dirs[hit]
    return float(distance_to_surface(points, h).mean()) if len(points) else 0.0


def bench_sweep(size: tuple[int, int], frames: int, resolution: int, backend: str) -> dict[str, Any]:
    """The overshoot sweep, raymarched and re-meshed: time per frame and geometric error."""
    camera = Camera()
    sweep = np.linspace(0.0, 3.5, frames)  # h = 4 has no surface left to mesh
    with Renderer(backend=backend) as renderer:
        route = MeshRoute(renderer, size, resolution)
        try:
            with renderer.current():
                route.frame(1.0, camera)  # warm-up
                started = time.perf_counter()
                mesh_errors, mesh_depth_errors, triangles = [], [], []
                for h in sweep:
                    _, distance = route.frame(float(h), camera)
                    triangles.append(route.triangles)
                mesh_ms = 1000.0 * (time.perf_counter() - started) / frames
                for h in sweep[:: max(1, frames // 4)]:
                    vertices = route.mesh(float(h))
                    if len(vertices):
                        mesh_errors.append(float(distance_to_surface(vertices, float(h)).mean()))
                    _, distance = route.frame(float(h), camera)
                    mesh_depth_errors.append(hit_point_error(camera, distance, float(h)))
        finally:
            route.release()
        scene = Scene(surface="triple-cos", s=1.0, r=math.pi, h=0.0)

        def sweep_ms(base: Scene) -> float:
            renderer.render(base.replace(h=1.0), camera, size)  # warm-up
            started = time.perf_counter()
            for h in sweep:
                renderer.render(base.replace(h=float(h)), camera, size)
            return 1000.0 * (time.perf_counter() - started) / frames

        march_ms = sweep_ms(scene)
        plain_ms = sweep_ms(scene.replace(shadows=False))
        march_errors = [hit_point_error(camera, renderer.render(scene.replace(h=float(h)), camera, size, aov="depth"), float(h))
                        for h in sweep[:: max(1, frames // 4)]]
    return {
        "frames": frames, "grid": resolution, "triangles_at_h1": int(np.interp(1.0, sweep, triangles)),
        "mesh_ms_per_frame": mesh_ms, "raymarch_ms_per_frame": march_ms, "speedup": mesh_ms / march_ms,
        "raymarch_no_shadows_ms_per_frame": plain_ms,
        "mesh_vertex_error": float(np.mean(mesh_errors)), "mesh_depth_error": float(np.mean(mesh_depth_errors)),
        "raymarch_depth_error": float(np.mean(march_errors)),
    }


def report(results: list[TracerResult], sweep: dict[str, Any] | None, info: dict[str, Any], size: tuple[int, int]) -> str:
    lines = [f"raymarch bench at {size[0]}x{size[1]} on {info['gl_renderer']} ({info['cpu']}, {info['cores']} cores)", ""]
    lines.append("| scene | tracer | mean steps | mean steps (hit pixels) | p99 steps | capped | ms/frame | x floor |")
    lines.append("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in results:
        lines.append(f"| {r.scene} | {r.tracer} | {r.mean_steps:.2f} | {r.mean_steps_hit:.2f} | {r.p99_steps:.0f} | "
                     f"{100 * r.capped:.3f}% | {r.ms_per_frame:.1f} | {r.times_floor:.2f} |")
    if sweep:
        lines += ["", f"Overshoot sweep, {sweep['frames']} frames, h from 0 to 3.5:", "",
                  "| route | ms/frame | mean distance of drawn points from the surface |", "| --- | ---: | ---: |",
                  f"| marching cubes {sweep['grid']}^3 (~{sweep['triangles_at_h1']} triangles at h = 1), re-meshed and drawn | "
                  f"{sweep['mesh_ms_per_frame']:.1f} | {sweep['mesh_depth_error']:.2e} (vertices {sweep['mesh_vertex_error']:.2e}) |",
                  f"| raymarch (default tracer, soft shadows and occlusion) | {sweep['raymarch_ms_per_frame']:.1f} | {sweep['raymarch_depth_error']:.2e} |",
                  f"| raymarch without soft shadows | {sweep['raymarch_no_shadows_ms_per_frame']:.1f} | same |",
                  "", (f"Raymarching is {sweep['speedup']:.2f} times faster per frame." if sweep["speedup"] >= 1 else
                       f"Raymarching takes {1 / sweep['speedup']:.2f} times the meshing route's time per frame.")]
    return "\n".join(lines)


def run_bench(args: argparse.Namespace) -> int:
    from ..model.errors import UsageError

    if args.repeats < 1:
        raise UsageError(f"--repeats: {args.repeats} is outside 1..1000")
    if args.sweep_frames < 2:
        raise UsageError(f"--sweep-frames: {args.sweep_frames} must be at least 2")
    results, info = bench_tracers(args.size, args.repeats, args.backend)
    sweep = None
    if not args.no_mesh:
        try:
            import skimage  # noqa: F401
        except ImportError:
            raise UsageError("the meshing comparison needs scikit-image: pip install 'raymarch[bench]' (or pass --no-mesh)") from None
        sweep = bench_sweep(args.size, args.sweep_frames, args.grid, args.backend)
    if args.json:
        print(json.dumps({"size": list(args.size), "machine": info, "tracers": [asdict(r) for r in results], "sweep": sweep}, indent=2))
    else:
        print(report(results, sweep, info, args.size))
    return 0


def register_command(commands: Any) -> None:
    from ..cli.options import parse_size

    parser = commands.add_parser("bench", help="steps and frame times of each tracer; raymarching against meshing")
    parser.add_argument("--size", type=parse_size, default=(512, 512), metavar="WxH", help="frame size (default 512x512)")
    parser.add_argument("--repeats", type=int, default=5, help="timed frames per measurement, after one warm-up (median)")
    parser.add_argument("--sweep-frames", type=int, default=12, help="frames of the overshoot sweep for the meshing comparison")
    parser.add_argument("--grid", type=int, default=96, help="marching-cubes grid (96^3 gives about 70,000 triangles)")
    parser.add_argument("--no-mesh", action="store_true", help="skip the meshing comparison (needs scikit-image)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--backend", choices=["auto", "egl", "osmesa"], default="auto")
    parser.set_defaults(run=run_bench)
