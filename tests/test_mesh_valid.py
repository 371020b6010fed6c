"""export-mesh is valid by construction (issue 24): every sheet and solid, in every format, read
as a slicer reads it (the float32 corners, vertices merged by position), is a closed, consistently
oriented 2-manifold with outward normals and no zero-area or intersecting triangles; manifold3d
takes it as a manifold and admesh finds nothing to fix.

The checks are tests/mesh_checks.py's, which share no code with raymarch. manifold3d and admesh
are used where installed; in CI (CI=true) a missing one fails the test instead of skipping it.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from raymarch.model.errors import UsageError
from raymarch.model.meshcheck import check_mesh, float32_positions
from raymarch.model.scene import Scene
from raymarch.printing.export import export_mesh, report

from mesh_checks import ADMESH_ZERO, Defects, admesh_report, check_file, judge, manifold3d_status, merge, read_soup

pytest.importorskip("skimage")





_made: dict[tuple, tuple[Path, str]] = {}


def export(tmp_path_factory, suffix: str, resolution: int = 128, cell_size: float | None = None,
           **scene: object) -> tuple[Path, str]:
    """The mesh export-mesh writes for a scene (made once per session), and its report."""
    key = (suffix, resolution, cell_size, *sorted(scene.items()))
    if key not in _made:
        out = tmp_path_factory.mktemp("mesh") / f"mesh{suffix}"
        result = export_mesh(Scene(**scene), out, resolution, cell_size)  # type: ignore[arg-type]
        _made[key] = (out, "\n".join(report(result, out)))
    return _made[key]


def name(case: dict) -> str:
    return " ".join(f"{k}={v}" for k, v in case.items())


def assert_valid(path: Path, said: str, intersections: bool = True) -> Defects:
    defects = check_file(path, intersections=intersections)
    assert defects.problems() == {}, (path.name, defects)
    assert "closed, consistently oriented 2-manifold" in said and "checked as written" in said, said
    return defects


# -- the cases of the issue, at the resolutions it names ---------------------------------------------------
ISSUE: dict[str, dict] = {
    "gyroid solid": dict(surface="gyroid", solid="positive"),
    "gyroid sheet c 0.3": dict(surface="gyroid", c=0.3, thickness=0.3),
    "gyroid solid at 129": dict(surface="gyroid", solid="positive", resolution=129),
    "schwarz D solid": dict(surface="schwarz-d", solid="positive"),
    "sheet grazing the box": dict(surface="gyroid", thickness=1.0, c=0.0),
}
#: The full intersection test takes some 20 s at 128^3 here: for the cases that had intersections.
ISSUE_INTERSECTIONS = {"gyroid solid", "sheet grazing the box"}


@pytest.mark.parametrize("name", list(ISSUE))
def test_the_issue_cases_are_valid_as_read_back(tmp_path_factory, name: str) -> None:
    out, said = export(tmp_path_factory, ".stl", **ISSUE[name])
    assert_valid(out, said, intersections=name in ISSUE_INTERSECTIONS)


@pytest.mark.parametrize("name", list(ISSUE))
def test_manifold3d_takes_the_issue_cases(tmp_path_factory, name: str) -> None:
    out, _ = export(tmp_path_factory, ".stl", **ISSUE[name])
    status = manifold3d_status(read_soup(out))
    judge("manifold3d", status)
    assert status == "NoError", (name, status)


@pytest.mark.parametrize("name", list(ISSUE))
def test_admesh_finds_nothing_to_fix_in_the_issue_cases(tmp_path_factory, name: str) -> None:
    out, _ = export(tmp_path_factory, ".stl", **ISSUE[name])
    found = admesh_report(out)
    judge("admesh", found)
    assert found is not None and {k: found[k] for k in ADMESH_ZERO} == dict.fromkeys(ADMESH_ZERO, 0), (name, found)


# -- many more: surfaces, levels, solids and sheets, resolutions, boxes ------------------------------------
def _cases() -> list[dict]:
    """A fixed draw of scenes like the issue's and unlike them: several surfaces, levels 0, the
    default and random ones, solids both ways, sheets of thickness 0.3 and 1, odd and even small
    resolutions (grids through the surfaces' symmetry points and beside them), other boxes, mm."""
    rng = np.random.default_rng(24)
    surfaces = {"gyroid": 1.2, "schwarz": 2.5, "schwarz-d": 1.1, "iwp": 2.5, "neovius": 8.0}
    shapes = [dict(solid="positive"), dict(solid="negative"), dict(thickness=0.3), dict(thickness=1.0)]
    resolutions = [16, 33, 64, 17, 24, 32, 41]
    cases = []
    for i, (surface, shape) in enumerate(itertools.product(surfaces, shapes)):
        case: dict = dict(surface=surface, **shape, resolution=resolutions[i % len(resolutions)])
        level = [0.0, None, round(float(rng.uniform(-0.5, 0.5)) * surfaces[surface], 3)][i % 3]
        if level is not None:  # None: the default level
            case["c"] = level
        if i % 5 == 4:
            case["bounds"] = round(float(rng.uniform(1.0, 4.0)), 3)
        if i % 7 == 3:
            case["cell_size"] = 20.0
        cases.append(case)
    return cases


CASES = _cases()


@pytest.mark.parametrize("case", CASES, ids=name)
def test_every_sheet_and_solid_is_valid_as_read_back(tmp_path_factory, case: dict) -> None:
    out, said = export(tmp_path_factory, ".stl", **case)
    assert_valid(out, said)
    status = manifold3d_status(read_soup(out))
    if status is not None:
        assert status == "NoError", status
    found = admesh_report(out)
    if found is not None:
        assert {k: found[k] for k in ADMESH_ZERO} == dict.fromkeys(ADMESH_ZERO, 0), found
    judge("manifold3d", status)
    judge("admesh", found)


@pytest.mark.parametrize("case", [dict(CASES[0], cell_size=20.0), dict(surface="schwarz-d", thickness=0.3, c=0.0, resolution=33, cell_size=20.0)],
                         ids=name)
def test_every_format_reads_back_as_the_same_valid_mesh(tmp_path_factory, case: dict) -> None:
    meshes = {}
    for suffix in (".stl", ".ply", ".obj", ".3mf"):
        out, said = export(tmp_path_factory, suffix, **case)
        assert_valid(out, said)
        vertices, faces = merge(read_soup(out))
        meshes[suffix] = {tuple(map(tuple, vertices[t].tolist())) for t in np.sort(faces, axis=1)}
    assert all(m == meshes[".stl"] for m in meshes.values())  # the same float32 positions in every format


# -- raymarch's own check catches the defects ----------------------------------------------------------------
def _small(n: int = 9):
    """A small valid mesh with level-set vertices and caps, and its grid."""
    from raymarch.gl.grid import GridSampler
    from raymarch.model.fields import drawn_field
    from raymarch.model.meshing import Grid, build_mesh

    scene = Scene(surface="gyroid", solid="positive", c=0.1)
    grid = Grid(scene.clip_half_size(), n)
    with GridSampler() as sampler:
        values = sampler.sample(scene, -grid.half, grid.step, grid.n)
    return build_mesh(values, grid, drawn_field(scene), closed=True), grid


def _check(mesh, grid, vertices=None, faces=None):
    points = float32_positions(mesh.vertices if vertices is None else vertices)
    return check_mesh(points, mesh.faces if faces is None else faces, True, mesh.grid_index, mesh.grid_axis,
                      float32_positions(grid.axis()))


def test_raymarch_checks_the_mesh_it_writes_and_finds_each_defect() -> None:
    mesh, grid = _small()
    assert mesh.on_level.any() and _check(mesh, grid).valid
    level = int(np.nonzero(mesh.grid_axis >= 0)[0][0])
    corner = int(np.nonzero(mesh.grid_axis == -1)[0][0])
    # A vertex moved onto another (the issue's repeated box corners) and off its grid edge.
    moved = mesh.vertices.copy()
    moved[level] = moved[corner]
    found = _check(mesh, grid, vertices=moved)
    assert found.coincident == 1 and found.off_grid == 1 and not found.valid
    # A triangle turned over; a triangle dropped; a triangle doubled.
    turned = mesh.faces.copy()
    turned[0] = turned[0, ::-1]
    assert _check(mesh, grid, faces=turned).misoriented_edges == 3
    assert _check(mesh, grid, faces=mesh.faces[1:]).open_edges == 3
    assert _check(mesh, grid, faces=np.concatenate([mesh.faces, mesh.faces[:1]])).overused_edges == 3
    # A zero-area triangle: one corner moved onto the line through the others (a side of a cap
    # triangle along a grid line, so that the line is exact in float32 too).
    p = mesh.vertices
    a, b, c = next(t for f in mesh.faces for t in itertools.permutations(f) if np.sum(p[t[0]] == p[t[1]]) == 2)
    flat = p.copy()
    flat[c] = 0.5 * (p[a] + p[b])
    assert np.sum(flat[c] == p[a]) == 2
    assert _check(mesh, grid, vertices=flat).degenerate >= 1
    # Inward normals.
    assert "inward normals" in _check(mesh, grid, faces=mesh.faces[:, ::-1]).problems()


def test_raymarch_finds_intersecting_triangles_in_a_cube() -> None:
    def tetra(x: float):
        return np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) * 0.1 + [x, 0.5, 0.5]

    faces = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    planes = np.array([0.0, 1.0, 2.0], dtype=np.float32)
    for (x1, x2), meet in (((0.45, 0.55), True), ((0.3, 0.7), False)):
        points = np.concatenate([tetra(x1), tetra(x2)]).astype(np.float32)
        found = check_mesh(points, np.concatenate([faces, faces + 4]), True, np.zeros((8, 3), dtype=np.int64),
                           np.full(8, 3), planes)  # all inside the cube from grid point 0
        assert found.off_grid == 0 and (found.intersecting > 0) == meet, found
        assert found.open_edges == found.overused_edges == found.degenerate == 0


def test_a_mesh_that_fails_the_check_is_refused_and_not_written(tmp_path: Path, monkeypatch) -> None:
    import raymarch.printing.export as export_module

    real = export_module.build_mesh

    def broken(*args, **kwargs):
        mesh = real(*args, **kwargs)
        vertices = mesh.vertices.copy()
        a, b, c = mesh.faces[0]
        vertices[c] = 0.5 * (vertices[a] + vertices[b])  # closed, but a zero-area triangle
        return type(mesh)(vertices, mesh.faces, mesh.on_level, mesh.on_box, mesh.closed, mesh.grid_index, mesh.grid_axis)

    monkeypatch.setattr(export_module, "build_mesh", broken)
    out = tmp_path / "bad.stl"
    with pytest.raises(UsageError, match="not a valid solid"):
        export_mesh(Scene(surface="gyroid", solid="positive"), out, resolution=16)
    assert not out.exists()


def test_the_independent_checks_find_the_defects_of_the_issue(tmp_path: Path) -> None:
    """What the checks above rely on: they see the issue's defects in a mesh that has them."""
    from raymarch.io.meshes import write_stl

    mesh, grid = _small(17)
    out = tmp_path / "bad.stl"
    write_stl(out, mesh.vertices, mesh.faces)
    assert check_file(out).problems() == {}
    # A vertex on another's position (the issue's repeated box corners): collapsed, zero-area triangles.
    level = np.nonzero(mesh.grid_axis >= 0)[0]
    corner = np.nonzero(mesh.grid_axis == -1)[0]
    near = level[np.argmin(np.linalg.norm(mesh.vertices[level] - mesh.vertices[corner[0]], axis=1))]
    moved = mesh.vertices.copy()
    moved[near] = moved[corner[0]]
    write_stl(out, moved, mesh.faces)
    found = check_file(out)
    assert found.collapsed > 0 and found.zero_area > 0, found
    status, fixes = manifold3d_status(read_soup(out)), admesh_report(out)
    if status is not None:
        assert status != "NoError"
    if fixes is not None:
        assert fixes["Degenerate facets"] > 0 and fixes["Facets removed"] > 0
    # Two neighbouring corners of a cap swapped: triangles folded over each other in the face (the
    # issue's inverted triangles where a sheet grazes the box).
    caps = set(corner.tolist())
    a, b = next((f[i], f[(i + 1) % 3]) for f in mesh.faces for i in range(3) if {f[i], f[(i + 1) % 3]} <= caps)
    swapped = mesh.vertices.copy()
    swapped[[a, b]] = swapped[[b, a]]
    write_stl(out, swapped, mesh.faces)
    assert check_file(out).self_intersecting > 0
    judge("manifold3d", status)
    judge("admesh", fixes)


def test_raymarch_finds_a_pinched_vertex() -> None:
    """Two tetrahedra sharing one corner: every edge on two triangles, but two fans at that corner."""
    corners = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) * 0.1
    points = np.concatenate([corners + 0.5, -corners + 0.5 + 0.2 * np.array([1, 1, 1])]).astype(np.float32)
    points[4] = points[0]  # the shared corner, written twice: merged by position
    faces = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    found = check_mesh(points, np.concatenate([faces, faces + 4]), True, np.zeros((8, 3), dtype=np.int64), np.full(8, 3),
                       np.array([0.0, 1.0], dtype=np.float32))
    assert found.coincident == 1 and found.pinched_vertices == 1 and found.open_edges == 0, found
