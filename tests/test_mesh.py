"""raymarch export-mesh: watertight, outward sheets and solids capped on the clip box, every vertex
on the exact geometry, the volume of the exact solid, every format read back, bad input refused."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from raymarch.cli.main import main as raymarch
from raymarch.gl.grid import GridSampler
from raymarch.model.fields import drawn_field
from raymarch.model.meshing import EDGE_MARGIN, Grid, build_mesh, closed_and_oriented
from raymarch.model.scene import Scene

from reference_nodal import BUILTINS as REFERENCE

trimesh = pytest.importorskip("trimesh")
pytest.importorskip("skimage")

N = 48  # grid points per side: small, quick meshes
SAMPLES = 400_000  # Monte Carlo points: a standard error near 0.3% of the volume


@pytest.fixture(scope="module")
def sampler():
    with GridSampler() as grid_sampler:
        yield grid_sampler


def export(tmp_path: Path, capsys, name: str, *options: str) -> tuple[Path, str]:
    out = tmp_path / name
    assert raymarch(["export-mesh", "-o", str(out), "--resolution", str(N), *options]) == 0
    return out, capsys.readouterr().out


def monte_carlo_volume(inside, half: float, seed: int = 1) -> float:
    """The volume of {inside} in [-half, half]^3 from uniform samples, in float64."""
    p = np.random.default_rng(seed).uniform(-half, half, (SAMPLES, 3))
    return float(np.mean(inside(p[:, 0], p[:, 1], p[:, 2]))) * (2.0 * half) ** 3


def load(path: Path):
    return trimesh.load(path, force="mesh")


def test_the_gpu_samples_the_field_the_float64_reference_computes(sampler) -> None:
    for scene in (Scene(surface="gyroid", thickness=0.3, c=0.1), Scene(surface="schwarz"),
                  Scene(surface="iwp", solid="negative", c=-1.0, bounds=2.5)):
        half = scene.clip_half_size()
        grid = Grid(half, 20)
        values = sampler.sample(scene, -half, grid.step, grid.n)
        axis = grid.axis()
        x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
        f = REFERENCE[scene.surface](x, y, z) - scene.c
        expected = {None: f, "negative": -f}[scene.solid] if scene.thickness == 0.0 else scene.thickness - np.abs(f)
        assert np.abs(values - expected).max() < 2e-5, scene.surface


def test_a_gyroid_sheet_is_a_watertight_outward_solid_of_the_exact_volume(tmp_path: Path, capsys) -> None:
    out, report = export(tmp_path, capsys, "sheet.stl", "--surface", "gyroid", "--thickness", "0.3", "--c", "0")
    mesh = load(out)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.is_volume
    half = math.pi
    exact = monte_carlo_volume(lambda x, y, z: np.abs(REFERENCE["gyroid"](x, y, z)) < 0.3, half)
    assert mesh.volume > 0 and abs(mesh.volume - exact) < 0.01 * exact, (mesh.volume, exact)
    assert f"{len(mesh.faces)} triangles" in report and "closed" in report and "enclosed volume" in report
    assert np.allclose(mesh.bounds, [[-half] * 3, [half] * 3])


@pytest.mark.parametrize("surface, solid, c, bounds", [("iwp", "positive", -1.0, "2.2"), ("schwarz-d", "negative", 0.3, "cell")])
def test_a_solid_in_any_box_has_the_exact_volume(tmp_path: Path, capsys, surface, solid, c, bounds) -> None:
    out, _ = export(tmp_path, capsys, "solid.ply", "--surface", surface, "--solid", solid, "--c", str(c), "--bounds", bounds)
    mesh = load(out)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    half = math.pi if bounds == "cell" else float(bounds)
    sign = 1.0 if solid == "positive" else -1.0
    exact = monte_carlo_volume(lambda x, y, z: sign * (REFERENCE[surface](x, y, z) - c) > 0, half)
    assert abs(mesh.volume - exact) < 0.01 * exact, (mesh.volume, exact)


def test_every_vertex_is_on_a_level_set_or_on_a_box_face(sampler) -> None:
    scene = Scene(surface="gyroid", thickness=0.25, c=0.2, bounds=2.5)
    field, half = drawn_field(scene), 2.5
    grid = Grid(half, 40)
    mesh = build_mesh(sampler.sample(scene, -half, grid.step, grid.n), grid, field, closed=True)
    assert mesh.closed and closed_and_oriented(mesh.faces)
    poly = scene.poly()
    assert poly is not None
    p = mesh.vertices
    f = REFERENCE["gyroid"](p[:, 0], p[:, 1], p[:, 2])
    slope = np.linalg.norm(poly.gradient(p), axis=1)
    off_level = np.minimum(np.abs(f - 0.2 - 0.25), np.abs(f - 0.2 + 0.25)) / slope
    off_box = np.abs(np.abs(p).max(axis=1) - half)
    assert np.all(np.abs(p) <= half)
    # On the exact geometry, but where the surface passes within the margin of a grid point: there
    # the vertex keeps the margin from it, off the surface by at most that much.
    off = np.minimum(off_level, off_box)
    assert off.max() <= EDGE_MARGIN * grid.step, off.max() / grid.step
    assert np.mean(off < 1e-9 * half) > 0.99
    # Caps are flat and box edges sharp: the corners of the box, where the sheet covers them, are vertices.
    on_two_faces = np.sum(np.isclose(np.abs(p), half, rtol=0, atol=0), axis=1) >= 2
    assert on_two_faces.any()
    assert mesh.distances(field, half).max() <= EDGE_MARGIN * grid.step


def test_every_format_reads_back_as_the_same_closed_mesh(tmp_path: Path, capsys) -> None:
    options = ("--surface", "schwarz", "--solid", "positive", "--c", "0.5", "--cell-size", "20")
    meshes = {}
    for suffix in (".stl", ".ply", ".obj", ".3mf"):
        out, report = export(tmp_path, capsys, f"p{suffix}", *options)
        assert " mm" in report
        if suffix == ".3mf":
            with zipfile.ZipFile(out) as archive:
                names = set(archive.namelist())
                assert {"[Content_Types].xml", "_rels/.rels", "3D/3dmodel.model"} <= names
                root = ET.fromstring(archive.read("3D/3dmodel.model"))
            ns = {"m": "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"}
            assert root.get("unit") == "millimeter"
            vertices = np.array([[float(v.get(k)) for k in "xyz"] for v in root.iterfind(".//m:vertex", ns)])
            faces = np.array([[int(t.get(k)) for k in ("v1", "v2", "v3")] for t in root.iterfind(".//m:triangle", ns)])
            meshes[suffix] = trimesh.Trimesh(vertices, faces, process=False)
            try:
                import lxml  # noqa: F401  (trimesh's 3MF reader needs it)
            except ImportError:
                continue
            assert len(load(out).faces) == len(faces)
        else:
            meshes[suffix] = load(out)
    counts = {len(m.faces) for m in meshes.values()}
    assert len(counts) == 1
    for suffix, mesh in meshes.items():
        assert mesh.is_watertight and mesh.is_winding_consistent, suffix
        assert np.allclose(mesh.bounds, [[-10.0] * 3, [10.0] * 3], atol=1e-5), suffix  # one period is 20 mm
    scale = 20.0 / (2.0 * math.pi)
    exact = monte_carlo_volume(lambda x, y, z: REFERENCE["schwarz"](x, y, z) > 0.5, math.pi) * scale**3
    for mesh in meshes.values():
        assert abs(mesh.volume - exact) < 0.01 * exact


def test_a_box_wholly_inside_the_solid_is_the_box(sampler) -> None:
    scene = Scene(surface="schwarz", solid="positive", c=-2.9, bounds=0.4)
    grid = Grid(0.4, 9)
    mesh = build_mesh(sampler.sample(scene, -0.4, grid.step, grid.n), grid, drawn_field(scene), closed=True)
    assert mesh.closed and len(mesh.faces) == 6 * 2 * 8 * 8
    box = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    assert box.is_watertight and math.isclose(box.volume, 0.8**3, rel_tol=1e-12)


def test_a_bare_surface_is_an_open_mesh_on_the_surface(tmp_path: Path, capsys) -> None:
    out, report = export(tmp_path, capsys, "bare.obj", "--surface", "schwarz", "--c", "0.3")
    assert "open surface" in report and "--thickness" in report
    mesh = load(out)
    assert not mesh.is_watertight and len(mesh.faces) > 1000
    p = mesh.vertices
    f = REFERENCE["schwarz"](p[:, 0], p[:, 1], p[:, 2])
    assert np.abs(f - 0.3).max() < 1e-6


@pytest.mark.parametrize("options", [("--surface", "triple-cos", "--h", "1"), ("--surface", "lame", "--p", "3", "--r", "2",
                                                                           "--bounds", "2.5"), ("--surface", "mucube",)])
def test_the_other_surfaces_mesh_bare(tmp_path: Path, capsys, options) -> None:
    out, report = export(tmp_path, capsys, "other.ply", *options)
    assert "open surface" in report
    assert len(load(out).faces) > 100


@pytest.mark.parametrize("options, message", [
    (("-o", "{tmp}/mesh.xyz"), "'.xyz' is not a mesh format"),
    (("-o", "{tmp}/missing/mesh.stl"), "does not exist"),
    (("-o", "{tmp}/mesh.stl", "--resolution", "600"), "--resolution"),
    (("-o", "{tmp}/mesh.stl", "--resolution", "4"), "--resolution"),
    (("-o", "{tmp}/mesh.stl", "--solid", "positive", "--c", "2.95", "--resolution", "16"), "nothing to mesh"),
    (("-o", "{tmp}/mesh.stl", "--surface", "lame", "--solid", "positive"), "--solid"),
    (("-o", "{tmp}/mesh.stl", "--thickness", "0.2", "--bounds", "none"), "--bounds"),
    (("-o", "{tmp}/mesh.stl", "--surface", "lame", "--bounds", "2", "--cell-size", "10"), "--cell-size"),
    (("-o", "{tmp}/mesh.stl", "--thickness", "0.2", "--cell-size", "-1"), "--cell-size"),
])
def test_bad_input_is_one_line_and_exit_2_with_nothing_written(tmp_path: Path, capsys, options, message) -> None:
    args = [a.replace("{tmp}", str(tmp_path)) for a in options]
    assert raymarch(["export-mesh", "--surface", "schwarz", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert list(tmp_path.rglob("*")) == [] or all(p.is_dir() for p in tmp_path.rglob("*"))
