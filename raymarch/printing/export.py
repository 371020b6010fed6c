"""``raymarch export-mesh``'s work: the drawn field sampled by the GPU, meshed, measured, written.

:func:`mesh_scene` makes the mesh of what a scene draws inside its clip box
(:mod:`raymarch.model.meshing`); :func:`export_mesh` checks everything first, then meshes and
writes it (:mod:`raymarch.io.meshes`), scaled to millimetres when a cell size is given.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

from ..gl.grid import GridSampler
from ..io.files import check_writable
from ..io.meshes import check_mesh_path, write_mesh
from ..model.errors import UsageError
from ..model.fields import DrawnField, drawn_field
from ..model.meshcheck import MeshCheck, check_mesh, float32_positions
from ..model.meshing import MAX_RESOLUTION, MESH_EXTRA, Grid, Mesh, bodies, build_mesh, check_resolution, enclosed_volume
from ..model.scene import Scene
from ..model.values import is_real, to_float

__all__ = ["DEFAULT_RESOLUTION", "MeshExport", "check_mesh_support", "mesh_box", "mesh_scale", "mesh_scene",
           "export_mesh", "report"]

#: Grid points per side of the box when none is asked for.
DEFAULT_RESOLUTION = 128


@dataclass(frozen=True)
class MeshExport:
    """A mesh made from a scene, with how it was made and what it measures (in world units;
    ``scale`` turns them into the file's units)."""

    mesh: Mesh
    grid: Grid
    field: DrawnField
    scale: float
    unit: str
    max_distance: float
    volume: float | None
    bodies: int
    sample_seconds: float
    mesh_seconds: float
    renderer_name: str
    check: MeshCheck
    check_seconds: float

    @property
    def triangles(self) -> int:
        """Number of triangles."""
        return int(len(self.mesh.faces))


def check_mesh_support() -> None:
    """A UsageError saying how to get scikit-image when marching cubes is missing."""
    try:
        import skimage.measure  # noqa: F401  (the mesh extra)
    except ImportError:
        raise UsageError(f"export-mesh needs scikit-image for marching cubes: {MESH_EXTRA}") from None


def mesh_box(scene: Scene) -> float:
    """Half-size B of the box [−B, B]³ meshed: the scene's clip box, which must be finite."""
    half = scene.clip_half_size()
    if half is None:
        why = "the unbounded lattice cannot be meshed" if scene.bounds is None else f"{scene.surface} has no period cell"
        raise UsageError(f"--bounds: {why}; give a clip box --bounds B (or 'cell' for a periodic surface)")
    return half


#: The sizes of one period a printer can hold, in millimetres (1 µm to 100 m): float32 coordinates
#: of the mesh files stay exact to far better than a printer's step across that range.
MIN_CELL_MM, MAX_CELL_MM = 1e-3, 1e5


def mesh_scale(scene: Scene, cell_size: float | None) -> tuple[float, str]:
    """The factor from world units to the file's, and the unit's name: with ``cell_size`` (mm per
    period), millimetres; without, world units written as they are."""
    if cell_size is None:
        return 1.0, "units"
    if (not is_real(cell_size) or not math.isfinite(to_float(cell_size))
            or not MIN_CELL_MM <= to_float(cell_size) <= MAX_CELL_MM):
        raise UsageError(f"--cell-size: {cell_size!r} is outside [{MIN_CELL_MM:g}, {MAX_CELL_MM:g}] millimetres "
                         "(a printable period)")
    period = scene.period()
    if period is None:
        raise UsageError(f"--cell-size: {scene.surface} does not repeat, so it has no cell to size; scale it yourself")
    return to_float(cell_size) / period, "mm"


def check_sampling(scene: Scene, resolution: int) -> None:
    """Refuse a grid too coarse for the field it samples: a trigonometric polynomial whose highest
    frequency along an axis is ω needs a step below π/ω there (two samples per wavelength, the
    Nyquist limit); coarser samples alias, and marching cubes would write a mesh of a field that
    is not the scene's."""
    poly = scene.poly()
    if poly is None or not len(poly):
        return
    highest = max(float(abs(c)) for t in poly.terms for c in t.frequency)
    grid = Grid(mesh_box(scene), resolution)
    if grid.step * highest < math.pi:
        return
    needed = math.floor(2.0 * grid.half * highest / math.pi) + 2  # the least N with step * highest < pi
    if needed <= MAX_RESOLUTION:
        raise UsageError(f"--resolution: {resolution} points per side sample the field every {grid.step:.3g}, too coarse for "
                         f"its frequency {highest:g} (a step below pi/{highest:g} is needed); give --resolution "
                         f"{needed}..{MAX_RESOLUTION} or a smaller --bounds")
    largest = math.pi * (MAX_RESOLUTION - 1) / (2.0 * highest) * (1.0 - 1e-9)
    raise UsageError(f"--bounds: a box of half-size {grid.half:.6g} is too big to mesh the field (frequency {highest:g}) "
                     f"without aliasing at --resolution {MAX_RESOLUTION} or less; give --bounds B with B at most "
                     f"{largest:.6g}")


def mesh_scene(scene: Scene, resolution: int, sampler: GridSampler) -> tuple[Mesh, Grid, DrawnField, float, float]:
    """The mesh of what ``scene`` draws in its clip box from an N³ grid (N = ``resolution``):
    the mesh, the grid, the field, and the seconds spent sampling and meshing."""
    grid = Grid(mesh_box(scene), check_resolution(resolution))
    field = drawn_field(scene)
    started = time.perf_counter()
    values = sampler.sample(scene, -grid.half, grid.step, grid.n)
    sampled = time.perf_counter()
    mesh = build_mesh(values, grid, field, closed=field.kind != "surface")
    del values
    if field.kind != "surface" and not mesh.closed:
        raise UsageError(f"the mesh at --resolution {resolution} did not close; try another resolution")
    return mesh, grid, field, sampled - started, time.perf_counter() - sampled


def export_mesh(scene: Scene, out: Path, resolution: int = DEFAULT_RESOLUTION, cell_size: float | None = None,
                backend: str = "auto", inputs: Iterable[Any] = ()) -> MeshExport:
    """Mesh ``scene`` and write it to ``out`` (.stl, .ply, .obj or .3mf). Every check that can
    fail on the input runs before any work; nothing is written when one fails, and ``out`` is
    never one of ``inputs`` (paths, or (option, path) pairs, the command read)."""
    check_mesh_path(out)
    check_resolution(resolution)
    mesh_box(scene)
    check_sampling(scene, resolution)
    scale, unit = mesh_scale(scene, cell_size)
    drawn_field(scene)
    check_mesh_support()
    check_writable(out, inputs=inputs)
    with GridSampler(backend=backend) as sampler:
        mesh, grid, field, sample_seconds, mesh_seconds = mesh_scene(scene, resolution, sampler)
        renderer_name = sampler.renderer_name
    started = time.perf_counter()
    points = float32_positions(mesh.vertices, scale)  # what every format writes
    checked = check_mesh(points, mesh.faces, mesh.closed, mesh.grid_index, mesh.grid_axis,
                         float32_positions(grid.axis(), scale))
    if mesh.closed and not checked.valid:
        raise UsageError(f"the mesh at --resolution {resolution} is not a valid solid as written "
                         f"({', '.join(checked.problems())}); try another resolution")
    check_seconds = time.perf_counter() - started
    distance = float(mesh.distances(field, grid.half).max()) if len(mesh.vertices) else 0.0
    volume = enclosed_volume(mesh.vertices, mesh.faces) if mesh.closed else None
    write_mesh(out, points, mesh.faces, title=_title(scene))
    pieces = bodies(mesh.faces, len(mesh.vertices))
    return MeshExport(mesh, grid, field, scale, unit, distance, volume, pieces, sample_seconds, mesh_seconds, renderer_name,
                      checked, check_seconds)


def _title(scene: Scene) -> str:
    name = scene.formula if scene.surface == "formula" else scene.surface
    if scene.thickness > 0.0:
        return f"raymarch: {name}, the sheet |f - c| < {scene.thickness:g} at c = {scene.c:g}"
    if scene.solid is not None:
        return f"raymarch: {name}, the solid f {'>' if scene.solid == 'positive' else '<'} {scene.c:g}"
    return f"raymarch: {name}, the surface f = {scene.c:g}"


def report(result: MeshExport, out: Path) -> list[str]:
    """What ``raymarch export-mesh`` prints: triangles, the largest vertex distance from the
    exact geometry, the enclosed volume, and how the mesh was made."""
    mesh, grid, scale = result.mesh, result.grid, result.scale
    mm = result.unit == "mm"
    length = " mm" if mm else ""
    volume_unit = " mm^3" if mm else ""
    pieces = "1 body" if result.bodies == 1 else f"{result.bodies} separate bodies"
    lines = [f"wrote {out} ({result.triangles} triangles, {len(mesh.vertices)} vertices, {pieces})"]
    if mesh.closed and result.check.valid:
        lines.append("closed, consistently oriented 2-manifold (outward normals): the sheet or solid with its caps "
                     "on the clip box")
        lines.append("checked as written (float32, vertices merged by position): every edge on two triangles running "
                     "opposite ways, one fan around every vertex, no zero-area or intersecting triangles")
    else:
        lines.append("open surface: to print it, give it a thickness (--thickness T) or make it a solid "
                     "(--solid positive|negative)")
        if result.check.problems():
            lines.append(f"as written: {', '.join(result.check.problems())}")
    lines.append(f"largest vertex distance from the exact surface or box: {result.max_distance * scale:.3g}{length} "
                 f"({result.max_distance / grid.step:.3g} grid steps)")
    if result.volume is not None:
        share = 100.0 * result.volume / (2.0 * grid.half) ** 3
        lines.append(f"enclosed volume: {result.volume * scale ** 3:.6g}{volume_unit} ({share:.2f}% of the box)")
    side = 2.0 * grid.half * scale
    units = "" if mm else " (world units; --cell-size MM writes millimetres)"
    lines.append(f"grid {grid.n}^3 over a box {side:.6g}{length} on a side{units}; sampled in {result.sample_seconds:.2f} s "
                 f"on {result.renderer_name}, meshed in {result.mesh_seconds:.2f} s, checked in {result.check_seconds:.2f} s")
    return lines
