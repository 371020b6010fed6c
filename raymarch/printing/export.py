"""``raymarch export-mesh``'s work: the drawn field sampled by the GPU, meshed, measured, written.

:func:`mesh_scene` makes the mesh of what a scene draws inside its clip box
(:mod:`raymarch.model.meshing`); :func:`export_mesh` checks everything first, then meshes and
writes it (:mod:`raymarch.io.meshes`), scaled to millimetres when a cell size is given.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ..gl.grid import GridSampler
from ..io.files import OutputError, atomic_path, check_writable, same_file
from ..io.meshes import check_mesh_path, write_mesh
from ..model.errors import UsageError
from ..model.fields import DrawnField, drawn_field
from ..model.meshcheck import MeshCheck, check_mesh, float32_positions
from ..model.meshing import MAX_RESOLUTION, MESH_EXTRA, Grid, Mesh, bodies, build_mesh, check_resolution, enclosed_volume
from ..model.polys import scene_poly
from ..model.scene import Scene
from ..model.values import is_real, to_float
from ..model.walls import Design, box_axes, design_field, sample_grid
from .design import DesignOptions, Resolved, resolve
from .measure import RAY_POINTS, Feature, Measures, drop_small_bodies, measure, mesh_area

__all__ = ["DEFAULT_RESOLUTION", "MeshExport", "check_mesh_support", "mesh_box", "mesh_grid", "mesh_scale",
           "mesh_scene",
           "export_mesh", "report", "report_json"]

#: Surface points the walls and channels of a design sheet are measured from, not refined around
#: the shortest: its field (a closest point by Newton's method per point) costs some ten times the
#: level field's, and its wall is the design's by construction, which these rays check.
DESIGN_RAYS = 4_000
#: Grid points per side of the cube (along the longest side of a box) when none is asked for.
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
    measures: Measures | None = None
    measure_seconds: float = 0.0
    min_body: float | None = None
    design: Resolved | None = None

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


def mesh_box(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """The low and high corners of the box meshed: the scene's clip box (``--box``, or the cube
    [−B, B]³ of ``--bounds``), which must be finite."""
    if scene.box is None and scene.clip_half_size() is None:
        why = "the unbounded lattice cannot be meshed" if scene.bounds is None else f"{scene.surface} has no period cell"
        raise UsageError(f"--bounds: {why}; give a clip box --bounds B (or 'cell' for a periodic surface) or "
                         "--box X0,Y0,Z0,X1,Y1,Z1")
    box = scene.clip_box()
    assert box is not None
    low, high = box
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(high > low)):
        raise UsageError(f"--box: {scene.box!r} is not a box with X0 < X1, Y0 < Y1, Z0 < Z1 (finite)")
    return low, high


def mesh_grid(scene: Scene, resolution: int) -> Grid:
    """The grid the scene's clip box is meshed on: for the cube [−B, B]³ of ``--bounds`` (or a
    ``--box`` that is that cube) ``resolution`` points per side; for any other box
    ``resolution`` points along its longest side and as many along the others as keep their
    step at most that one's (:class:`raymarch.model.meshing.Grid`), the outer points on the faces."""
    low, high = mesh_box(scene)
    if _centred_cube(low, high):
        return Grid(float(high[0]), resolution)
    return Grid.for_box(low, high, resolution)


def _centred_cube(low: np.ndarray, high: np.ndarray) -> bool:
    return bool(np.all(high == high[0]) and np.all(low == -high))


def _field_box(grid: Grid) -> float | tuple[np.ndarray, np.ndarray]:
    """What the design fields take for the box: the cube's half-size, or the corners."""
    return grid.half if grid.is_cube else (grid.low, grid.high)


def _planes(grid: Grid, scale: float) -> np.ndarray | tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The grid's coordinates as written (float32, scaled): one axis for the cube, three for a box."""
    if grid.is_cube:
        return float32_positions(grid.axis(), scale)
    x, y, z = (float32_positions(a, scale) for a in grid.axes())
    return x, y, z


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
    grid = mesh_grid(scene, resolution)
    if grid.step * highest < math.pi:
        return
    needed = math.floor(2.0 * grid.half * highest / math.pi) + 2  # the least N with step * highest < pi
    option = "--bounds" if scene.box is None else "--box"
    per = "per side" if grid.is_cube else "along the box's longest side"
    if needed <= MAX_RESOLUTION:
        raise UsageError(f"--resolution: {resolution} points {per} sample the field every {grid.step:.3g}, too coarse "
                         f"for its frequency {highest:g} (a step below pi/{highest:g} is needed); give --resolution "
                         f"{needed}..{MAX_RESOLUTION} or a smaller {option}")
    largest = math.pi * (MAX_RESOLUTION - 1) / (2.0 * highest) * (1.0 - 1e-9)
    if scene.box is not None:
        raise UsageError(f"--box: a box whose longest side is {2.0 * grid.half:.6g} is too big to mesh the field "
                         f"(frequency {highest:g}) without aliasing at --resolution {MAX_RESOLUTION} or less; give a "
                         f"box whose sides are at most {2.0 * largest:.6g}")
    raise UsageError(f"--bounds: a box of half-size {grid.half:.6g} is too big to mesh the field (frequency {highest:g}) "
                     f"without aliasing at --resolution {MAX_RESOLUTION} or less; give --bounds B with B at most "
                     f"{largest:.6g}")


def check_design_sampling(design: Design, field: DrawnField, half: float | Grid, resolution: int, option: str,
                          scale: float = 1.0, unit: str = "") -> None:
    """Refuse a grid too coarse for a design sheet's thinnest wall: two grid steps across it at
    least (a wall of fewer steps loses pieces between the samples). ``half``: the cube
    [−half, half]³, or a Grid's box (the step along its longest side). Lengths are said in the
    file's units (``scale``, ``unit``)."""
    box = _field_box(half) if isinstance(half, Grid) else half
    side = 2.0 * (half.half if isinstance(half, Grid) else half)  # the longest side
    per = "along the box's longest side" if isinstance(half, Grid) and not half.is_cube else "per side"
    thinnest = (min(design.low, design.high) if design.kind == "wall"
                else 2.0 * min(design.low, design.high) / _steepest(field, box))
    step = side / (resolution - 1)
    if thinnest >= 2.0 * step:
        return
    needed = math.ceil(2.0 * side / thinnest) + 1
    if needed <= MAX_RESOLUTION:
        raise UsageError(f"--resolution: {resolution} points {per} give a step of {step * scale:.3g}{unit}, too "
                         f"coarse for the thinnest wall {thinnest * scale:.3g}{unit} of {option} (two steps across it "
                         f"are needed); give --resolution {needed}..{MAX_RESOLUTION}")
    raise UsageError(f"{option}: its thinnest wall {thinnest * scale:.3g}{unit} needs --resolution {needed}, past "
                     f"{MAX_RESOLUTION}; give a thicker wall or a smaller box")


def _steepest(field: DrawnField, half: float | tuple[np.ndarray, np.ndarray]) -> float:
    """max |∇g| of a level-offset field over a 24³ grid of the box (the wall 2T/|∇f| at its thinnest)."""
    points = np.stack(np.meshgrid(*box_axes(half, 24), indexing="ij"), axis=-1).reshape(-1, 3)
    return max(float(np.linalg.norm(field.gradient(points), axis=-1).max()), 1e-300)


def mesh_scene(scene: Scene, resolution: int, sampler: GridSampler | None,
               design: Design | None = None) -> tuple[Mesh, Grid, DrawnField, float, float]:
    """The mesh of what ``scene`` draws in its clip box from its grid (:func:`mesh_grid`, N =
    ``resolution``): the mesh, the grid, the field, and the seconds spent sampling and meshing.
    With a ``design`` its float64 field is sampled here (no ``sampler``) instead of the scene's
    drawn field; so is the drawn field of a box that is not a centred cube (the GPU samples
    cubic grids only)."""
    grid = mesh_grid(scene, check_resolution(resolution))
    started = time.perf_counter()
    if design is not None:
        field = design_field(_design_poly(scene), scene.c, design, _field_box(grid))
        values = sample_grid(field, grid.axes() if not grid.is_cube else (grid.axis(),) * 3)
    elif not grid.is_cube:
        field = drawn_field(scene)
        values = sample_grid(field, grid.axes())
    else:
        assert sampler is not None
        field = drawn_field(scene)
        values = sampler.sample(scene, -grid.half, grid.step, grid.n)
    sampled = time.perf_counter()
    mesh = build_mesh(values, grid, field, closed=field.kind != "surface")
    del values
    if field.kind != "surface" and not mesh.closed:
        raise UsageError(f"the mesh at --resolution {resolution} did not close; try another resolution")
    return mesh, grid, field, sampled - started, time.perf_counter() - sampled


def _design_poly(scene: Scene) -> Any:
    poly = scene_poly(scene.surface, scene.formula, True, scene.blend)
    if poly is None:
        raise UsageError(f"sheets are made of trigonometric polynomials, not {scene.surface}")
    return poly


def _positive(option: str, value: float | None, unit: str) -> float | None:
    if value is None:
        return None
    if not is_real(value) or not math.isfinite(to_float(value)) or to_float(value) <= 0.0:
        raise UsageError(f"{option}: {value!r} is not a positive number of {unit}")
    return to_float(value)


def check_print_options(scene: Scene, out: Path, cell_size: float | None, nozzle: float | None,
                        min_body: float | None, report_path: Path | None, inputs: Iterable[Any],
                        kind: str | None = None) -> None:
    """Refuse, before any work, a 3MF without a cell size (3MF is in millimetres), ``--nozzle``
    without ``--cell-size``, either of ``--nozzle``/``--min-body`` for a bare surface, and a
    ``--report`` that is the mesh or an input."""
    if check_mesh_path(out) == ".3mf" and cell_size is None:
        raise UsageError(f"-o: {out}: 3MF is in millimetres; give --cell-size MM (the length of one period)")
    if nozzle is not None and cell_size is None:
        raise UsageError("--nozzle: the nozzle is in millimetres; give --cell-size MM too")
    _positive("--nozzle", nozzle, "millimetres")
    _positive("--min-body", min_body, "mm^3" if cell_size is not None else "cubic world units")
    if (nozzle is not None or min_body is not None) and (kind or drawn_field(scene).kind) == "surface":
        option = "--nozzle" if nozzle is not None else "--min-body"
        raise UsageError(f"{option}: a bare surface has no walls or bodies; give --thickness T or --solid")
    if report_path is not None:
        if Path(report_path) == Path(out) or same_file(report_path, out):
            raise OutputError("--report", f"{report_path} is the -o mesh; write the report to another file")
        check_writable(report_path, "--report", inputs=[*inputs, ("-o", out)])


def export_mesh(scene: Scene, out: Path, resolution: int = DEFAULT_RESOLUTION, cell_size: float | None = None,
                backend: str = "auto", inputs: Iterable[Any] = (), nozzle: float | None = None,
                min_body: float | None = None, report_path: Path | None = None,
                design: DesignOptions | None = None) -> MeshExport:
    """Mesh ``scene`` and write it to ``out`` (.stl, .ply, .obj or .3mf), and its printability
    report as JSON to ``report_path`` if given. Every check that can fail on the input runs before
    any work; nothing is written when one fails, and no output is one of ``inputs`` (paths, or
    (option, path) pairs, the command read). ``nozzle`` (mm) refuses a design whose thinnest wall
    is thinner; ``min_body`` (mm³, or cubic world units without a cell size) drops smaller bodies.
    ``design``: --wall, --wall-grade, --thickness-grade, --density (:mod:`raymarch.printing.design`)."""
    inputs = list(inputs)
    check_mesh_path(out)
    check_resolution(resolution)
    mesh_box(scene)
    box_grid = mesh_grid(scene, resolution)
    check_sampling(scene, resolution)
    scale, unit = mesh_scale(scene, cell_size)
    drawn_field(scene)
    resolved = resolve(scene, design or DesignOptions(), _field_box(box_grid), scale if cell_size is not None else None)
    scene = resolved.scene
    plan = resolved.design
    if plan is not None:
        option = ("--density" if resolved.solved is not None else "--wall" if plan.kind == "wall" and plan.axis is None
                  else "--wall-grade" if plan.kind == "wall" else "--thickness-grade")
        check_design_sampling(plan, design_field(_design_poly(scene), scene.c, plan, _field_box(box_grid)), box_grid,
                              resolution, option, scale, " mm" if unit == "mm" else "")
    check_print_options(scene, out, cell_size, nozzle, min_body, report_path, inputs,
                        "sheet" if plan is not None else None)
    check_mesh_support()
    check_writable(out, inputs=inputs)
    if plan is not None:
        mesh, grid, field, sample_seconds, mesh_seconds = mesh_scene(scene, resolution, None, plan)
        renderer_name = "numpy (float64)"
    elif not box_grid.is_cube:
        mesh, grid, field, sample_seconds, mesh_seconds = mesh_scene(scene, resolution, None)
        renderer_name = "numpy (float64)"
    else:
        with GridSampler(backend=backend) as sampler:
            mesh, grid, field, sample_seconds, mesh_seconds = mesh_scene(scene, resolution, sampler)
            renderer_name = sampler.renderer_name
    dropped, dropped_volume = 0, 0.0
    if min_body is not None and mesh.closed:
        mesh, dropped, dropped_volume = drop_small_bodies(mesh, min_body / scale ** 3)
    started = time.perf_counter()
    points = float32_positions(mesh.vertices, scale)  # what every format writes
    checked = check_mesh(points, mesh.faces, mesh.closed, mesh.grid_index, mesh.grid_axis,
                         _planes(grid, scale))
    if mesh.closed and not checked.valid:
        raise UsageError(f"the mesh at --resolution {resolution} is not a valid solid as written "
                         f"({', '.join(checked.problems())}); try another resolution")
    check_seconds = time.perf_counter() - started
    distance = float(mesh.distances(field, grid).max()) if len(mesh.vertices) else 0.0
    volume = enclosed_volume(mesh.vertices, mesh.faces) if mesh.closed else None
    started = time.perf_counter()
    measures = (measure(mesh, grid, field, dropped, dropped_volume, 0.0 if min_body is None else min_body / scale ** 3,
                        RAY_POINTS if plan is None else DESIGN_RAYS, refine=plan is None)
                if mesh.closed else None)
    measure_seconds = time.perf_counter() - started
    if nozzle is not None and measures is not None:
        wall = measures.wall
        if wall is None:
            raise UsageError(f"--nozzle: no wall of the design could be measured inside the box at --resolution "
                             f"{resolution}, so it cannot be checked against the {nozzle:g} mm nozzle")
        if wall.length * scale < nozzle:
            where = ", ".join(f"{x * scale:.3g}" for x in wall.start)
            raise UsageError(f"--nozzle: the thinnest wall is {wall.length * scale:.3g} mm (at {where} mm), thinner "
                             f"than the {nozzle:g} mm nozzle; give a larger --thickness, --wall or --cell-size")
    pieces = bodies(mesh.faces, len(mesh.vertices))
    result = MeshExport(mesh, grid, field, scale, unit, distance, volume, pieces, sample_seconds, mesh_seconds,
                        renderer_name, checked, check_seconds, measures, measure_seconds, min_body, resolved)
    write_mesh(out, points, mesh.faces, title=_title(scene, plan, scale, unit))
    if report_path is not None:
        text = json.dumps(report_json(result, out, scene), indent=2) + "\n"
        with atomic_path(Path(report_path)) as temporary:
            temporary.write_text(text, encoding="utf-8")
    return result


def _title(scene: Scene, design: Design | None = None, scale: float = 1.0, unit: str = "units") -> str:
    name = scene.formula if scene.surface == "formula" else scene.surface
    if design is not None:
        return f"raymarch: {name}, the sheet of {design.describe(scale, ' ' + unit)} on f = {scene.c:g}"
    region = scene.region
    if region.kind == "sheet":
        return f"raymarch: {name}, the sheet |f - c| < {region.half_width:g} at c = {region.level:g}"
    if region.kind == "solid":
        return f"raymarch: {name}, the solid f {'>' if region.sign > 0 else '<'} {region.level:g}"
    return f"raymarch: {name}, the surface f = {region.level:g}"


def report(result: MeshExport, out: Path) -> list[str]:
    """What ``raymarch export-mesh`` prints: triangles, the largest vertex distance from the
    exact geometry, the enclosed volume, and how the mesh was made."""
    mesh, grid, scale = result.mesh, result.grid, result.scale
    mm = result.unit == "mm"
    length = " mm" if mm else ""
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
    if result.design is not None:
        lines.extend(result.design.summary(scale, result.unit))
        warning = design_warning(result)
        if warning is not None:
            lines.append(f"warning: {warning}")
    lines.extend(_measure_lines(result))
    units = "" if mm else " (world units; --cell-size MM writes millimetres)"
    if grid.is_cube:
        where = f"grid {grid.n}^3 over a box {2.0 * grid.half * scale:.6g}{length} on a side{units}"
    else:
        nx, ny, nz = grid.shape
        corners = " x ".join(f"[{lo * scale:.6g}, {hi * scale:.6g}]" for lo, hi in zip(grid.low, grid.high))
        steps = ", ".join(f"{h * scale:.4g}" for h in grid.steps)
        where = (f"grid {nx} x {ny} x {nz} over the box {corners}{length}{units} ({grid.n} points along its longest "
                 f"side; steps {steps}{length})")
    lines.append(f"{where}; sampled in {result.sample_seconds:.2f} s "
                 f"on {result.renderer_name}, meshed in {result.mesh_seconds:.2f} s, checked in {result.check_seconds:.2f} s, "
                 f"measured in {result.measure_seconds:.2f} s")
    return lines


def design_warning(result: MeshExport) -> str | None:
    """What the report says when a wall design's thinnest measured wall is well below its design
    wall: the sheet is wider there than the surface's reach (a radius of curvature, or half a
    channel), its faces fold, and the field falls back to the distance estimate."""
    design = None if result.design is None else result.design.design
    measures = result.measures
    if design is None or design.kind != "wall" or measures is None or measures.wall is None:
        return None
    least = min(design.low, design.high)
    if measures.wall.length >= 0.9 * least:
        return None
    unit = " mm" if result.unit == "mm" else " units"
    return (f"the thinnest wall measured is {measures.wall.length * result.scale:.3g}{unit}, under the design's "
            f"{least * result.scale:.3g}{unit}: the wall is wider than the surface's reach there (a radius of "
            f"curvature or half a channel), where its faces fold; a thinner wall or a larger --cell-size avoids it")


def _units(result: MeshExport) -> tuple[str, str, str]:
    if result.unit == "mm":
        return "mm", "mm^2", "mm^3"
    return "units", "units^2", "units^3"


def _point(point: tuple[float, float, float], scale: float) -> str:
    return "(" + ", ".join(f"{x * scale:.4g}" for x in point) + ")"


def _feature_line(name: str, feature: Feature | None, scale: float, length: str, none: str) -> str:
    if feature is None:
        return f"{name}: {none}"
    return (f"{name}: {feature.length * scale:.4g} {length} along the normal from {_point(feature.start, scale)} to "
            f"{_point(feature.end, scale)} {length} (the least of {feature.rays} rays from surface vertices"
            f"{', refined' if feature.refined else ''})")


def _measure_lines(result: MeshExport) -> list[str]:
    measures, scale = result.measures, result.scale
    if measures is None:
        if result.volume is None:
            return []
        return [f"enclosed volume: {result.volume * scale ** 3:.6g}"]
    length, area, volume = _units(result)
    said = "" if result.unit == "mm" else " (model units: give --cell-size MM for millimetres)"
    lines = [f"enclosed volume: {measures.volume * scale ** 3:.6g} ± {measures.volume_error * scale ** 3:.2g} {volume}"
             f"{said} (the exact solid by quadrature: {measures.exact_volume * scale ** 3:.6g})",
             f"relative density: {100.0 * measures.density:.2f}% ± {100.0 * measures.density_error:.2f}% of the box",
             "surface area: " + (f"{measures.area * scale ** 2:.6g} ± {measures.area_error * scale ** 2:.2g} {area}"
                                 if measures.area_error is not None else f"{measures.area * scale ** 2:.6g} {area}"),
             _feature_line("thinnest wall", measures.wall, scale, length, "none closes inside the box"),
             _feature_line("narrowest channel", measures.channel, scale, length,
                           "none closes inside the box (every channel runs out of it)")]
    if measures.dropped:
        lines.append(f"dropped {measures.dropped} {'body' if measures.dropped == 1 else 'bodies'} smaller than "
                     f"--min-body {result.min_body:g} {volume} ({measures.dropped_volume * scale ** 3:.3g} {volume} in all)")
    if measures.bodies > 1:
        shown = ", ".join(f"{v * scale ** 3:.4g}" for v in measures.body_volumes[:6])
        more = ", ..." if measures.bodies > 6 else ""
        lines.append(f"bodies: {measures.bodies}, volumes {shown}{more} {volume}")
    return lines


def report_json(result: MeshExport, out: Path, scene: Scene) -> dict[str, Any]:
    """The printability report that ``--report`` writes, in the mesh file's units."""
    scale, measures = result.scale, result.measures
    length, area, volume = _units(result)
    plan = None if result.design is None else result.design.design
    data: dict[str, Any] = {
        "mesh": str(out), "title": _title(result.design.scene if result.design else scene, plan, scale, result.unit),
        "units": {"length": length, "area": area, "volume": volume},
        "unit_note": "millimetres (--cell-size)" if result.unit == "mm" else "model units (no --cell-size given)",
        "resolution": result.grid.n, "box_side": 2.0 * result.grid.half * scale,
        "box": {"low": [float(x) * scale for x in result.grid.low], "high": [float(x) * scale for x in result.grid.high]},
        "grid": list(result.grid.shape),
        "triangles": result.triangles, "vertices": int(len(result.mesh.vertices)), "closed": result.mesh.closed,
        "valid": bool(result.mesh.closed and result.check.valid), "bodies": result.bodies,
        "max_vertex_distance": result.max_distance * scale,
    }
    if result.design is not None:
        data.update(result.design.json(scale, result.unit))
        data["design_warning"] = design_warning(result)
    if measures is None:  # an open surface: its area only
        data["area"] = {"value": mesh_area(result.mesh.vertices, result.mesh.faces) * scale ** 2, "error": None}
        return data

    def feature(f: Feature | None) -> dict[str, Any] | None:
        if f is None:
            return None
        return {"length": f.length * scale, "start": [x * scale for x in f.start], "end": [x * scale for x in f.end],
                "rays": f.rays, "refined": f.refined}

    data.update({
        "volume": {"value": measures.volume * scale ** 3, "error": measures.volume_error * scale ** 3,
                   "exact_estimate": measures.exact_volume * scale ** 3},
        "relative_density": {"value": measures.density, "error": measures.density_error},
        "area": {"value": measures.area * scale ** 2,
                 "error": None if measures.area_error is None else measures.area_error * scale ** 2},
        "thinnest_wall": feature(measures.wall), "narrowest_channel": feature(measures.channel),
        "body_volumes": [v * scale ** 3 for v in measures.body_volumes],
        "dropped_bodies": {"count": measures.dropped, "volume": measures.dropped_volume * scale ** 3,
                           "min_body": result.min_body},
    })
    return data
