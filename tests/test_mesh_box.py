"""export-mesh meshes any axis-aligned --box (issue 24), not only the centred cube of --bounds: the
mesh read back from the file spans exactly the box (x the cell-size scale), is valid as slicers
read it, holds the exact solid's volume (against an independent Monte Carlo of the exact solid),
has its caps flat on the box faces, and a --wall design in a box has its millimetres face to face.
A cube given as --box is the --bounds mesh."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from raymarch.cli.main import main as raymarch
from raymarch.model.fields import drawn_field
from raymarch.model.meshing import Grid, build_mesh
from raymarch.model.scene import Scene
from raymarch.model.walls import sample_grid
from raymarch.printing.export import export_mesh

from mesh_checks import ADMESH_ZERO, admesh_report, check_file, face_to_face, judge, manifold3d_status, merge, read_soup
from reference_nodal import BUILTINS as REFERENCE

pytest.importorskip("skimage")

#: An off-origin box with three unequal sides (world units), and the level the solids and sheets use.
BOX = (-1.3, 0.4, -2.1, 2.9, 2.2, 0.35)
BOX_TEXT = ",".join(f"{x:g}" for x in BOX)
LOW, HIGH = np.array(BOX[:3]), np.array(BOX[3:])
C = 0.2
THICKNESS = 0.35
CELL = 10.0
SCALE = CELL / (2.0 * np.pi)  # mm per world unit of the gyroid's 2 pi period
N = 36
SHAPES = {"solid": ("--solid", "positive"), "sheet": ("--thickness", str(THICKNESS))}




def export(tmp_path: Path, capsys, name: str, *options: str, resolution: int = N) -> tuple[Path, str, dict]:
    out = tmp_path / name
    report = tmp_path / (name + ".json")
    assert raymarch(["export-mesh", "-o", str(out), "--resolution", str(resolution), "--report", str(report),
                     *options]) == 0
    return out, capsys.readouterr().out, json.loads(report.read_text())


def exact_inside(shape: str, points: np.ndarray) -> np.ndarray:
    """The exact solid (f > c) or sheet (|f − c| < T) of the reference gyroid at ``points`` (world units)."""
    f = REFERENCE["gyroid"](*points.T)
    return f > C if shape == "solid" else np.abs(f - C) < THICKNESS


@pytest.mark.parametrize("suffix", [".stl", ".3mf"])
@pytest.mark.parametrize("shape", list(SHAPES))
def test_a_box_is_meshed_to_its_faces_and_valid(tmp_path: Path, capsys, shape: str, suffix: str) -> None:
    out, said, data = export(tmp_path, capsys, f"{shape}{suffix}", "--surface", "gyroid", "--c", str(C),
                             *SHAPES[shape], "--box", BOX_TEXT, "--cell-size", str(CELL))
    assert "closed, consistently oriented 2-manifold" in said and "checked as written" in said, said
    soup = read_soup(out)
    points = soup.reshape(-1, 3).astype(np.float64)
    # Measured: the bounding box read back is the box x scale to float32 rounding (some 6e-8).
    for found, wanted in ((points.min(axis=0), LOW * SCALE), (points.max(axis=0), HIGH * SCALE)):
        assert np.all(np.abs(found - wanted) <= 1e-6 * np.abs(HIGH - LOW).max() * SCALE), (found, wanted)
    assert data["box"]["low"] == pytest.approx(list(LOW * SCALE)) and data["box"]["high"] == pytest.approx(
        list(HIGH * SCALE))
    nx, ny, nz = data["grid"]
    assert nx == N and ny < nx and nz < nx  # N along the longest side (x: 4.2), fewer along the others
    defects = check_file(out)
    assert defects.problems() == {}, defects
    status = manifold3d_status(soup)
    judge("manifold3d", status)
    assert status == "NoError", status
    if suffix == ".stl":
        found = admesh_report(out)
        judge("admesh", found)
        assert found is not None and {k: found[k] for k in ADMESH_ZERO} == dict.fromkeys(ADMESH_ZERO, 0), found


@pytest.mark.parametrize("shape", list(SHAPES))
def test_the_volume_in_a_box_is_the_exact_solids_by_monte_carlo(tmp_path: Path, capsys, shape: str) -> None:
    out, said, data = export(tmp_path, capsys, f"{shape}.stl", "--surface", "gyroid", "--c", str(C),
                             *SHAPES[shape], "--box", BOX_TEXT)
    vertices, faces = merge(read_soup(out))
    v = vertices.astype(np.float64)
    a, b, c = (v[faces[:, i]] for i in range(3))
    volume = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
    assert volume == pytest.approx(data["volume"]["value"], rel=1e-5)
    rng = np.random.default_rng(24)
    count = 1_000_000
    inside = exact_inside(shape, LOW + (HIGH - LOW) * rng.random((count, 3)))
    box_volume = float(np.prod(HIGH - LOW))
    fraction = float(inside.mean())
    mc, mc_error = fraction * box_volume, np.sqrt(fraction * (1.0 - fraction) / count) * box_volume
    # Measured (N = 36): solid 11.076 against 11.072 ± 0.0091, sheet 4.371 against 4.360 ± 0.0079 (the report's
    # error bar 0.0082: the sheet is some three steps thick); 4 sigma of both together allowed.
    allowed = 4.0 * np.hypot(mc_error, data["volume"]["error"])
    assert abs(volume - mc) <= allowed, (volume, mc, mc_error, data["volume"])
    assert data["relative_density"]["value"] == pytest.approx(volume / box_volume, rel=1e-5)
    print(f"{shape}: mesh {volume:.5g}, Monte Carlo {mc:.5g} ± {mc_error:.2g}, report {data['volume']}")


def test_a_cube_given_as_box_is_the_bounds_mesh(tmp_path: Path) -> None:
    cube = Scene(surface="gyroid", c=C, solid="positive", bounds=2.0)
    as_box = Scene(surface="gyroid", c=C, solid="positive", box=(-2.0, -2.0, -2.0, 2.0, 2.0, 2.0))
    one, two = tmp_path / "bounds.stl", tmp_path / "box.stl"
    export_mesh(cube, one, 24)
    export_mesh(as_box, two, 24)
    assert np.array_equal(read_soup(one), read_soup(two))
    # And the box code path (a Grid of corners) gives the cube's triangles from the same samples.
    field = drawn_field(cube)
    cube_grid, box_grid = Grid(2.0, 24), Grid.for_box(np.full(3, -2.0), np.full(3, 2.0), 24)
    assert box_grid.shape == (24, 24, 24) and not box_grid.is_cube
    for k in range(3):
        assert np.array_equal(box_grid.axis(k), cube_grid.axis())
    values = sample_grid(field, cube_grid.axes())
    first = build_mesh(values.copy(), cube_grid, field, closed=True)
    second = build_mesh(values.copy(), box_grid, field, closed=True)
    assert np.array_equal(first.faces, second.faces) and np.array_equal(first.vertices, second.vertices)


def test_the_box_grid_has_its_planes_on_the_faces_and_near_equal_steps() -> None:
    grid = Grid.for_box(LOW, HIGH, N)
    sides = HIGH - LOW
    h = sides.max() / (N - 1)
    assert grid.shape[0] == N
    for k in range(3):
        axis = grid.axis(k)
        assert axis[0] == LOW[k] and axis[-1] == HIGH[k]
        steps = np.diff(axis)
        assert np.all(steps <= h * (1 + 1e-12)) and np.all(steps > h * (1 - 1.0 / (len(axis) - 1)) * (1 - 1e-12))


@pytest.mark.parametrize("shape", list(SHAPES))
def test_every_cap_vertex_lies_on_a_box_face(tmp_path: Path, shape: str) -> None:
    options = dict(solid="positive") if shape == "solid" else dict(thickness=THICKNESS)
    scene = Scene(surface="gyroid", c=C, box=BOX, **options)  # type: ignore[arg-type]
    result = export_mesh(scene, tmp_path / "m.stl", 30, CELL)
    mesh = result.mesh
    caps = mesh.vertices[~mesh.on_level]
    assert len(caps) > 100
    on_face = (caps == LOW) | (caps == HIGH)
    assert np.all(on_face.any(axis=1))
    # Every triangle with its three corners in one face plane is flat in it, as written (float32):
    # the caps are exact, and they cover every face where the solid meets it.
    soup = read_soup(tmp_path / "m.stl").astype(np.float64)
    capped = np.zeros(len(soup), dtype=bool)
    for k in range(3):
        for face in (LOW[k], HIGH[k]):
            plane = float(np.float32(face * SCALE))
            capped |= np.all(soup[:, :, k] == plane, axis=1)
    flat = soup[capped]
    normal = np.cross(flat[:, 1] - flat[:, 0], flat[:, 2] - flat[:, 0])
    assert np.all(np.count_nonzero(np.abs(normal) > 0.0, axis=1) == 1)  # axis-aligned, non-degenerate
    area = 0.5 * np.abs(normal).sum()
    # The exact cap area: the share of the six faces inside the solid, by Monte Carlo on each face.
    rng = np.random.default_rng(7)
    expected, error = 0.0, 0.0
    for k in range(3):
        u, v = [j for j in range(3) if j != k]
        for face in (LOW[k], HIGH[k]):
            p = LOW + (HIGH - LOW) * rng.random((200_000, 3))
            p[:, k] = face
            share = float(exact_inside(shape, p).mean())
            side = (HIGH[u] - LOW[u]) * (HIGH[v] - LOW[v]) * SCALE ** 2
            expected += share * side
            error += (np.sqrt(share * (1 - share) / len(p)) * side) ** 2
    assert abs(area - expected) <= 4.0 * np.sqrt(error) + 0.01 * expected, (area, expected)


def walls_in_box(path: Path, low: np.ndarray, high: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """As tests/test_mesh_walls.py's walls_on_mesh, for a box (mm): per level-set vertex at least
    ``margin`` inside the box, the distance to the sheet's other face (caps left out)."""
    vertices, faces = merge(read_soup(path))
    v = vertices.astype(np.float64)
    tol = 1e-5 * float(np.max(high - low))
    on_box = np.any((np.abs(v - low) <= tol) | (np.abs(v - high) <= tol), axis=1)
    positive = REFERENCE["gyroid"](*(v / SCALE).T) > 0.0
    inner = np.all((v > low + margin) & (v < high - margin), axis=1) & ~on_box
    walls, where = [], []
    for side in (True, False):
        query = np.nonzero(inner & (positive == side))[0]
        walls.append(face_to_face(v, faces, (positive == side) | on_box, query))
        where.append(v[query])
    return np.concatenate(walls), np.concatenate(where)


WALL_BOX = (-2.5, -1.0, 0.5, 4.0, 3.0, 5.0)


def test_a_wall_in_a_box_is_its_millimetres_face_to_face(tmp_path: Path, capsys) -> None:
    wall = 1.0
    text = ",".join(f"{x:g}" for x in WALL_BOX)
    out, said, data = export(tmp_path, capsys, "w.stl", "--surface", "gyroid", "--wall", str(wall), "--box", text,
                             "--cell-size", str(CELL), resolution=40)
    assert "wall 1 mm" in said and data["design"]["low"] == pytest.approx(wall)
    low, high = np.array(WALL_BOX[:3]) * SCALE, np.array(WALL_BOX[3:]) * SCALE
    assert check_file(out).problems() == {}
    measured, _ = walls_in_box(out, low, high, 1.5 * wall)
    assert len(measured) > 500
    spread = (measured.min(), np.median(measured), measured.max())
    # Measured: 0.994 / 1.000 / 1.007 mm at 1543 vertices (the faces are chords of the exact offsets, 2 % allowed).
    assert abs(spread[1] - wall) <= 0.005 * wall, spread
    assert np.all(np.abs(measured - wall) <= 0.02 * wall), spread
    assert abs(data["thinnest_wall"]["length"] - wall) <= 0.02 * wall


def test_a_grade_in_a_box_runs_from_its_low_face_to_its_high_face(tmp_path: Path, capsys) -> None:
    text = ",".join(f"{x:g}" for x in WALL_BOX)
    _, said, data = export(tmp_path, capsys, "g.stl", "--surface", "gyroid", "--wall-grade", "z:0.8,1.4", "--box",
                           text, "--cell-size", str(CELL), resolution=32)
    z0, z1 = WALL_BOX[2] * SCALE, WALL_BOX[5] * SCALE
    assert f"wall 0.8 mm at z = {z0:.6g} to 1.4 mm at z = {z1:.6g} (linear)" in said, said
    assert data["valid"]


def test_density_in_a_box_is_of_the_box(tmp_path: Path, capsys) -> None:
    _, said, data = export(tmp_path, capsys, "d.stl", "--surface", "gyroid", "--density", "0.3", "--solid", "positive",
                           "--box", BOX_TEXT, resolution=32)
    assert data["relative_density"]["value"] == pytest.approx(0.3, abs=0.01)
    assert data["box_side"] == pytest.approx(float(np.max(HIGH - LOW)))


def test_box_refusals(tmp_path: Path, capsys) -> None:
    def refused(*options: str) -> str:
        assert raymarch(["export-mesh", "-o", str(tmp_path / "x.stl"), *options]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "Traceback" not in err, err
        assert not (tmp_path / "x.stl").exists()
        return err
    err = refused("--surface", "gyroid", "--solid", "positive", "--box", "-40,0,0,40,1,1", "--resolution", "16")
    assert "--resolution" in err and "longest side" in err, err
    err = refused("--surface", "gyroid", "--solid", "positive", "--box", "-400,0,0,400,1,1", "--resolution", "16")
    assert "--box" in err, err
    err = refused("--surface", "gyroid", "--wall", "1", "--box", BOX_TEXT)
    assert "--wall" in err and "--cell-size" in err, err
