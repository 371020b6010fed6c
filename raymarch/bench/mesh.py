"""The meshing route ``raymarch bench`` compares against: marching cubes re-run for every frame of
the overshoot sweep, then a rasterised draw; and how far each route's points lie from the surface."""

from __future__ import annotations

import math
import time
from typing import Any, cast

import moderngl
import numpy as np

from ..gl.glpass import GLResource
from ..gl.renderer import Renderer
from ..gl.shaders import load_source
from ..model.camera import Camera
from ..model.errors import UsageError, install_hint
from ..model.lighting import AO_SAMPLES_MOVING, camera_light
from ..model.scene import Scene

MESH_EXTRA = install_hint("bench", "scikit-image")


def check_mesh_support() -> None:
    """Fail with a UsageError saying how to get scikit-image (for marching cubes) when it is missing."""
    try:
        import skimage  # noqa: F401
    except ImportError:
        raise UsageError(f"the meshing comparison needs scikit-image: {MESH_EXTRA} (or pass --no-mesh)") from None


def view_projection(camera: Camera, size: tuple[int, int], near: float = 0.05, far: float = 100.0) -> np.ndarray:
    """The camera's view and perspective projection as one 4x4 matrix (OpenGL clip space)."""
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


class MeshRoute(GLResource):
    """What a user without a raymarcher does: marching cubes per frame, then a rasterised draw."""

    def __init__(self, renderer: Renderer, size: tuple[int, int], resolution: int) -> None:
        from skimage.measure import marching_cubes  # the bench extra

        self.marching_cubes = marching_cubes
        self.ctx = renderer.ctx
        self.size = size
        self.axis = np.linspace(-math.pi, math.pi, resolution)
        grid = np.meshgrid(self.axis, self.axis, self.axis, indexing="ij")
        self.cosines = np.cos(grid[0]) + np.cos(grid[1]) + np.cos(grid[2])
        with renderer.current():
            self.program = self.ctx.program(vertex_shader=load_source("mesh.vert"), fragment_shader=load_source("mesh.frag"))
            self.color = self.ctx.texture(size, 4)
            self.distance = self.ctx.texture(size, 4, dtype="f4")
            self.depth = self.ctx.depth_renderbuffer(size)
            self.fbo = self.ctx.framebuffer([self.color, self.distance], self.depth)
        self.buffer: moderngl.Buffer | None = None
        self.vao: moderngl.VertexArray | None = None
        self.triangles = 0

    def mesh(self, h: float) -> np.ndarray:
        """Re-mesh the cell at overshoot ``h`` and upload the triangles; returns the vertices."""
        level = 1.0 - h
        if not (self.cosines.min() < level < self.cosines.max()):
            return np.zeros((0, 3))
        vertices, faces, normals, _ = self.marching_cubes(self.cosines, level, spacing=(self.axis[1] - self.axis[0],) * 3)
        vertices = vertices + self.axis[0]
        data = np.hstack([vertices[faces].reshape(-1, 3), -normals[faces].reshape(-1, 3)]).astype("f4")
        self.triangles = len(faces)
        if self.buffer is None or self.buffer.size < data.nbytes:
            if self.vao is not None:
                self.vao.release()
            if self.buffer is not None:
                self.buffer.release()
            self.buffer = self.ctx.buffer(reserve=max(data.nbytes, 1 << 20))
            self.vao = self.ctx.vertex_array(self.program, [(self.buffer, "3f 3f", "in_position", "in_normal")])
        self.buffer.write(data)
        return vertices

    def _uniform(self, name: str) -> moderngl.Uniform:
        return cast(moderngl.Uniform, self.program[name])

    def frame(self, h: float, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
        """Re-mesh, draw, read back: the colour and the distance from the eye (inf on a miss)."""
        vertices = self.mesh(h)
        self.fbo.use()
        self.fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self._uniform("u_view_projection").write(view_projection(camera, self.size).T.astype("f4").tobytes())
        self._uniform("u_eye").value = tuple(camera.eye)
        self._uniform("u_light_dir").value = tuple(camera_light(camera))
        if len(vertices) and self.vao is not None:
            self.vao.render(moderngl.TRIANGLES, vertices=3 * self.triangles)
        self.ctx.disable(moderngl.DEPTH_TEST)
        color = np.frombuffer(self.fbo.read(components=4, attachment=0), np.uint8)
        raw = np.frombuffer(self.fbo.read(components=4, attachment=1, dtype="f4"), np.float32)
        raw = raw.reshape(self.size[1], self.size[0], 4)
        distance = np.where(raw[..., 1] > 0.5, raw[..., 0], np.inf)[::-1]
        return color, distance

    def _release(self) -> None:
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

        def sweep_ms(base: Scene) -> float:  # frames as a moving slider draws them (few occlusion directions)
            renderer.color(base.replace(h=1.0), camera, size, 1, AO_SAMPLES_MOVING)  # warm-up
            started = time.perf_counter()
            for h in sweep:
                renderer.color(base.replace(h=float(h)), camera, size, 1, AO_SAMPLES_MOVING)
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


