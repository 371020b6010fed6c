"""export-mesh --wall, --wall-grade, --thickness-grade and --density: walls measured perpendicularly
on the written mesh (face to face, closest points on the triangles), densities against a Monte
Carlo of the exact solid, the refusals. Everything is checked with numpy references here and in
mesh_checks.py, never with raymarch's own fields."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from raymarch.cli.main import main as raymarch

from mesh_checks import admesh_report, check_file, distance_to_mesh, face_to_face, manifold3d_status, merge, read_soup
from reference_nodal import BUILTINS as REFERENCE

pytest.importorskip("skimage")

N = 40
CELL = 10.0
SCALE = CELL / (2.0 * np.pi)  # mm per world unit
HALF = CELL / 2.0
#: The walls on the mesh against the target: the faces are chords of the exact offset surfaces,
#: which sag by about h² κ / 8 (h the grid step): at 40 points over a 10 mm cell some 0.5 %, 2 % is
#: the bound asserted.
WALL_TOLERANCE = 0.02


def export(tmp_path: Path, capsys, name: str, *options: str, resolution: int = N) -> tuple[Path, str, dict]:
    out = tmp_path / name
    report = tmp_path / (name + ".json")
    assert raymarch(["export-mesh", "-o", str(out), "--resolution", str(resolution), "--report", str(report),
                     *options]) == 0
    return out, capsys.readouterr().out, json.loads(report.read_text())


def refused(tmp_path: Path, capsys, *options: str) -> str:
    before = set(tmp_path.iterdir())
    assert raymarch(["export-mesh", "-o", str(tmp_path / "x.stl"), "--resolution", "24", *options]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    assert set(tmp_path.iterdir()) == before  # nothing written, no temporary left
    return err.split(": error: ", 1)[-1]


def assert_printable(path: Path) -> None:
    defects = check_file(path)
    assert defects.problems() == {}, defects
    soup = read_soup(path)
    status = manifold3d_status(soup)
    assert status in (None, "NoError"), status
    fixes = admesh_report(path)
    if fixes is not None:
        assert all(fixes[k] == 0 for k in ("Degenerate facets", "Edges fixed", "Facets removed", "Facets added",
                                           "Facets reversed", "Backwards edges")), fixes


def walls_on_mesh(path: Path, surface: str, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Per level-set vertex of the written sheet at least ``margin`` mm inside the box, the distance
    to the sheet's other face (the triangles whose corners lie on the other side of f = 0, caps
    left out), and the vertices: the wall measured perpendicularly there."""
    vertices, faces = merge(read_soup(path))
    v = vertices.astype(np.float64)
    on_box = np.any(np.abs(np.abs(v) - HALF) <= 1e-5 * HALF, axis=1)
    positive = REFERENCE[surface](*(v / SCALE).T) > 0.0
    inner = np.all(np.abs(v) < HALF - margin, axis=1) & ~on_box
    walls, where = [], []
    for side in (True, False):
        query = np.nonzero(inner & (positive == side))[0]
        exclude = (positive == side) | on_box
        walls.append(face_to_face(v, faces, exclude, query))
        where.append(v[query])
    return np.concatenate(walls), np.concatenate(where)


@pytest.mark.parametrize("surface", ["gyroid", "neovius"])
def test_the_wall_is_its_millimetres_measured_perpendicularly(tmp_path: Path, capsys, surface: str) -> None:
    wall = 1.0
    out, said, data = export(tmp_path, capsys, f"{surface}.stl", "--surface", surface, "--wall", str(wall),
                             "--cell-size", str(CELL))
    assert "wall 1 mm" in said and data["design"] == {"kind": "wall", "low": pytest.approx(1.0),
                                                       "high": pytest.approx(1.0), "axis": None, "unit": "mm"}
    assert_printable(out)
    measured, _ = walls_on_mesh(out, surface, 1.5 * wall)
    assert len(measured) > 1000
    spread = (measured.min(), np.median(measured), measured.max())
    # Measured (gyroid) 0.994 / 1.000 / 1.006 mm, (Neovius) 0.993 / 1.000 / 1.010 mm; a level offset
    # of the same mean gives 1.1 to 1.4 mm on the gyroid and 1.2 to 25 mm on Neovius.
    assert abs(spread[1] - wall) <= 0.005 * wall, spread
    assert np.all(np.abs(measured - wall) <= WALL_TOLERANCE * wall), spread
    # The report's thinnest wall (rays along the normal through the exact field) is the design's.
    assert abs(data["thinnest_wall"]["length"] - wall) <= WALL_TOLERANCE * wall


def test_a_level_offset_of_the_same_volume_is_uneven_on_neovius(tmp_path: Path, capsys) -> None:
    """The reason for --wall: the sheet |f| < T with the wall sheet's density has walls far apart."""
    out, _, data = export(tmp_path, capsys, "t.stl", "--surface", "neovius", "--density", "0.3",
                          "--density-sheet", "thickness", "--cell-size", str(CELL))
    measured, _ = walls_on_mesh(out, "neovius", 1.5)
    assert measured.max() / measured.min() > 1.5


def test_wall_refusals(tmp_path: Path, capsys) -> None:
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--wall", "1")
    assert err.startswith("--wall:") and "--cell-size" in err
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--wall", "1", "--cell-size", "10", "--thickness", "0.3")
    assert err.startswith("--wall:") and "--thickness" in err
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--wall", "1", "--cell-size", "10", "--solid", "positive")
    assert err.startswith("--wall:") and "--solid" in err
    for bad in ("0", "-1", "5", "nan", "inf"):
        err = refused(tmp_path, capsys, "--surface", "gyroid", "--wall", bad, "--cell-size", "10")
        assert err.startswith("--wall:") and "(0, 5) mm" in err, err
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--wall", "1", "--cell-size", "10", "--density", "0.2")
    assert err.startswith("--density:")
    # a wall of fewer than two grid steps: --resolution named with the value needed
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--wall", "0.2", "--cell-size", "10")
    assert err.startswith("--resolution:") and "wall 0.2 mm" in err and "give --resolution 101.." in err, err


# -- densities against a Monte Carlo of the exact solid -------------------------------------------------
MC_POINTS = 100_000


def gradient(surface: str, p: np.ndarray) -> np.ndarray:
    h = 1e-6  # central differences of the independent reference
    return np.stack([(REFERENCE[surface](*(p + h * e).T) - REFERENCE[surface](*(p - h * e).T)) / (2 * h)
                     for e in np.eye(3)], axis=-1)


def reference_surface(surface: str, n: int = 120) -> tuple[np.ndarray, np.ndarray]:
    """A fine triangulation of f = 0 over the box (world units), its vertices moved onto f = 0 by
    Newton steps of the reference: distances to it are the distance to the surface within its chord
    sag, some 7e-4 here."""
    from skimage.measure import marching_cubes

    axis = np.linspace(-np.pi, np.pi, n)
    grid = REFERENCE[surface](*np.meshgrid(axis, axis, axis, indexing="ij"))
    vertices, faces, _, _ = marching_cubes(grid, 0.0, spacing=(axis[1] - axis[0],) * 3)
    p = vertices - np.pi
    for _ in range(6):
        g = gradient(surface, p)
        p = p - (REFERENCE[surface](*p.T) / np.einsum("ij,ij->i", g, g))[:, None] * g
    return p, faces


def within(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray, radius: float) -> np.ndarray:
    """Whether each point lies within ``radius`` of the triangles: the nearest vertex decides where
    it is nearer than ``radius`` (inside) or farther than ``radius`` plus the longest edge
    (outside); the points between get their distance to the triangles."""
    from scipy.spatial import cKDTree

    edges = vertices[faces] - vertices[np.roll(faces, 1, axis=1)]
    longest = float(np.linalg.norm(edges, axis=-1).max())
    nearest, _ = cKDTree(vertices).query(points)
    inside = nearest < radius
    unsure = np.nonzero(~inside & (nearest <= radius + longest))[0]
    inside[unsure] = distance_to_mesh(points[unsure], vertices, faces, neighbours=4) < radius
    return inside


def monte_carlo(inside: np.ndarray) -> tuple[float, float]:
    fraction = float(inside.mean())
    return fraction, float(np.sqrt(fraction * (1.0 - fraction) / len(inside)))


def mc_points(seed: int = 24) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (MC_POINTS, 3))


def test_density_of_a_wall_sheet_against_a_monte_carlo_of_the_exact_sheet(tmp_path: Path, capsys) -> None:
    target = 0.3
    _, said, data = export(tmp_path, capsys, "d.stl", "--surface", "gyroid", "--density", str(target),
                           "--cell-size", str(CELL), resolution=32)
    solved = data["density_target"]
    assert solved["solved"] == "wall" and solved["unit"] == "mm" and solved["target"] == target
    assert f"--density {target:g}: solved wall {solved['value']:.6g} mm" in said
    wall = solved["value"] / SCALE  # world units
    points = mc_points()
    vertices, faces = reference_surface("gyroid")
    fraction, sigma = monte_carlo(within(points, vertices, faces, 0.5 * wall))
    # Measured: solved 0.98329 mm; the Monte Carlo 0.2990 ± 0.0015 (1 sigma).
    assert abs(fraction - target) <= 3.0 * sigma + 1e-3, (fraction, sigma)
    # the mesh holds that volume too, within its own error bar and the chords' sag
    assert abs(data["relative_density"]["value"] - target) <= 3e-3


@pytest.mark.parametrize("solid", ["positive", "negative"])
def test_density_of_a_solid_solves_its_level(tmp_path: Path, capsys, solid: str) -> None:
    target = 0.3
    _, said, data = export(tmp_path, capsys, "s.stl", "--surface", "schwarz", "--solid", solid, "--density",
                           str(target))
    solved = data["density_target"]
    assert solved["solved"] == "level" and f"solved level c = {solved['value']:.6g}" in said
    f = REFERENCE["schwarz"](*mc_points().T)
    fraction, sigma = monte_carlo(f > solved["value"] if solid == "positive" else f < solved["value"])
    assert abs(fraction - target) <= 3.0 * sigma + 5e-4, (fraction, sigma)
    assert abs(data["relative_density"]["value"] - target) <= 3e-3


def test_density_of_a_level_offset_sheet_solves_its_thickness(tmp_path: Path, capsys) -> None:
    target = 0.2
    _, said, data = export(tmp_path, capsys, "t.stl", "--surface", "neovius", "--c", "0.5", "--density",
                           str(target), "--density-sheet", "thickness")
    solved = data["density_target"]
    assert solved["solved"] == "thickness" and f"solved thickness T = {solved['value']:.6g}" in said
    f = REFERENCE["neovius"](*mc_points().T)
    fraction, sigma = monte_carlo(np.abs(f - 0.5) < solved["value"])
    assert abs(fraction - target) <= 3.0 * sigma + 5e-4, (fraction, sigma)


def test_density_refusals(tmp_path: Path, capsys) -> None:
    for bad in ("0", "1", "-0.2", "nan"):
        err = refused(tmp_path, capsys, "--surface", "gyroid", "--density", bad)
        assert err.startswith("--density:") and "(0, 1)" in err, err
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--density", "0.3", "--thickness", "0.2")
    assert err.startswith("--density:") and "--thickness" in err
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--density-sheet", "thickness")
    assert err.startswith("--density-sheet:")
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--solid", "positive", "--density", "0.3",
                  "--density-sheet", "thickness")
    assert err.startswith("--density-sheet:")


# -- graded sheets --------------------------------------------------------------------------------------
def test_a_graded_wall_is_measured_thin_at_the_low_end_and_thick_at_the_high(tmp_path: Path, capsys) -> None:
    low, high = 0.8, 1.6
    out, said, data = export(tmp_path, capsys, "g.stl", "--surface", "gyroid", "--wall-grade", f"z:{low},{high}",
                             "--cell-size", str(CELL))
    assert data["design"] == {"kind": "wall", "low": pytest.approx(low), "high": pytest.approx(high), "axis": "z",
                              "unit": "mm"}
    assert "wall 0.8 mm at z = -5 to 1.6 mm at z = 5 (linear)" in said
    assert_printable(out)
    measured, where = walls_on_mesh(out, "gyroid", 1.0)
    z = where[:, 2]
    expected = low + (high - low) * (z + HALF) / CELL
    # the faces are w(x)/2 from the surface, w read where each face point is: the wall found
    # between the faces differs from that by the grade over half a wall at most (0.08 mm/mm x 0.8)
    keep = z < HALF - high  # the other face of a point nearer the top may be cut off by the box
    slack = WALL_TOLERANCE * expected + (high - low) / CELL * 0.5 * expected
    assert np.all(np.abs(measured - expected)[keep] <= slack[keep])
    bottom, top = measured[(z > -4.0) & (z < -3.0)], measured[(z > 2.0) & (z < 3.0)]
    assert len(bottom) > 50 and len(top) > 50
    # measured: 0.92 mm and 1.40 mm (expected 0.92 and 1.40)
    assert abs(np.median(bottom) - 0.92) < 0.02 and abs(np.median(top) - 1.40) < 0.03, (np.median(bottom),
                                                                                        np.median(top))


def test_a_graded_level_offset_puts_each_face_on_its_level(tmp_path: Path, capsys) -> None:
    out, said, data = export(tmp_path, capsys, "t.stl", "--surface", "schwarz", "--thickness-grade", "x:0.3,0.6")
    assert data["design"]["kind"] == "thickness" and data["design"]["axis"] == "x"
    vertices, _ = merge(read_soup(out))
    v = vertices.astype(np.float64)
    level = v[np.all(np.abs(v) < np.pi - 1e-4, axis=1)]
    f = REFERENCE["schwarz"](*level.T)
    thickness = 0.3 + 0.3 * (level[:, 0] + np.pi) / (2.0 * np.pi)
    error = np.abs(np.abs(f) - thickness)
    # every level-set vertex is on its level to float32 rounding; the few centres of marching cubes'
    # tunnels inside their cubes are only near it
    assert np.mean(error < 1e-6) > 0.99 and np.median(error) < 2e-7, np.sort(error)[-5:]


def test_grade_refusals(tmp_path: Path, capsys) -> None:
    for bad in ("z0.8,1.6", "w:0.8,1.6", "z:0.8", "z:a,b", "z:0.8,1.6,2"):
        err = refused(tmp_path, capsys, "--surface", "gyroid", "--wall-grade", bad, "--cell-size", "10")
        assert err.startswith("--wall-grade:") and "AXIS:A,B" in err or "numbers" in err, err
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--wall-grade", "z:0,1", "--cell-size", "10")
    assert err.startswith("--wall-grade:") and "(0, 5) mm" in err
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--wall-grade", "z:1,1.5")
    assert err.startswith("--wall-grade:") and "--cell-size" in err
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--wall-grade", "z:1,1.5", "--wall", "1", "--cell-size", "10")
    assert err.startswith("--wall-grade:")
    err = refused(tmp_path, capsys, "--surface", "gyroid", "--thickness-grade", "y:0.1,0.3", "--thickness", "0.2")
    assert err.startswith("--thickness-grade:") and "--thickness" in err


def test_a_wall_wider_than_the_surfaces_reach_is_reported(tmp_path: Path, capsys) -> None:
    """Lidinoid's faces fold at a 1 mm wall in a 10 mm cell (0.6 mm does not): the summary and the
    report say so instead of claiming the design's wall."""
    _, said, data = export(tmp_path, capsys, "l.stl", "--surface", "lidinoid", "--wall", "1", "--cell-size",
                           str(CELL), resolution=32)
    assert data["design_warning"] is not None and "reach" in data["design_warning"]
    assert "warning: the thinnest wall measured is" in said
    assert data["thinnest_wall"]["length"] < 0.9
