"""export-mesh's printability report (--report JSON and the summary), --nozzle, --min-body, the 3MF
unit rule, and the meshes as PrusaSlicer and admesh take them: sliced with nothing repaired."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from raymarch.cli.main import main as raymarch

from mesh_checks import IN_CI, admesh_report, check_file
from reference_nodal import BUILTINS as REFERENCE

pytest.importorskip("skimage")

N = 48
SHEET = ("--surface", "gyroid", "--thickness", "0.3", "--c", "0")
SOLID = ("--surface", "schwarz", "--solid", "positive", "--c", "0.5")
CELL = 20.0
SCALE = CELL / (2.0 * np.pi)


def export(tmp_path: Path, capsys, name: str, *options: str) -> tuple[Path, str, dict | None]:
    out = tmp_path / name
    report = tmp_path / (name + ".json")
    assert raymarch(["export-mesh", "-o", str(out), "--resolution", str(N), "--report", str(report), *options]) == 0
    said = capsys.readouterr().out
    return out, said, json.loads(report.read_text()) if report.exists() else None


def refused(tmp_path: Path, capsys, *options: str) -> str:
    before = set(tmp_path.iterdir())
    assert raymarch(["export-mesh", "--resolution", str(N), *options]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert set(tmp_path.iterdir()) == before  # nothing written, no temporary left
    return err


def gyroid(p: np.ndarray) -> np.ndarray:
    return REFERENCE["gyroid"](p[..., 0], p[..., 1], p[..., 2])


def gyroid_gradient_max() -> float:
    a = np.linspace(-np.pi, np.pi, 121)
    x, y, z = np.meshgrid(a, a, a, indexing="ij")
    h = 1e-6  # central differences of the independent reference
    grad = [(REFERENCE["gyroid"](*(q + h * (i == k) for k, q in enumerate((x, y, z))))
             - REFERENCE["gyroid"](*(q - h * (i == k) for k, q in enumerate((x, y, z))))) / (2 * h) for i in range(3)]
    return float(np.sqrt(sum(g * g for g in grad)).max())


def test_the_sheet_report_measures_volume_area_walls_channels_and_bodies(tmp_path: Path, capsys) -> None:
    out, said, data = export(tmp_path, capsys, "sheet.stl", *SHEET, "--cell-size", str(CELL))
    assert data is not None and data["units"] == {"length": "mm", "area": "mm^2", "volume": "mm^3"}
    assert data["valid"] and data["bodies"] == 3 and len(data["body_volumes"]) == 3
    # The volume's error bar covers an independent Monte Carlo of the exact sheet (3 sigma added).
    rng = np.random.default_rng(7)
    p = rng.uniform(-np.pi, np.pi, (1_000_000, 3))
    inside = np.abs(gyroid(p)) < 0.3
    box = (2 * np.pi) ** 3 * SCALE ** 3
    mc, sigma = inside.mean() * box, inside.std() / 1e3 * box
    volume = data["volume"]
    assert abs(volume["value"] - mc) <= volume["error"] + 3 * sigma, (volume, mc, sigma)
    assert 0 < volume["error"] < 0.005 * volume["value"]
    density = data["relative_density"]
    assert density["value"] == pytest.approx(volume["value"] / CELL ** 3, rel=1e-12)
    assert density["error"] == pytest.approx(volume["error"] / CELL ** 3, rel=1e-12)
    assert 0 < data["area"]["error"] < 0.01 * data["area"]["value"]
    # The thinnest wall joins the two faces f = -T and f = +T along the normal, and is within a
    # few per cent of 2T / max|grad f|, below which no wall can be (f changes by 2T across it).
    wall = data["thinnest_wall"]
    start, end = np.array(wall["start"]) / SCALE, np.array(wall["end"]) / SCALE
    assert sorted(np.round(gyroid(np.stack([start, end])), 6)) == [-0.3, 0.3]
    assert wall["length"] == pytest.approx(np.linalg.norm(end - start) * SCALE, rel=1e-9)
    least = 2 * 0.3 / gyroid_gradient_max() * SCALE
    assert least * (1 - 1e-3) <= wall["length"] <= least * 1.03
    channel = data["narrowest_channel"]
    assert channel is not None and channel["length"] > wall["length"]
    assert all(abs(x) <= CELL / 2 for x in channel["end"] + wall["end"])
    for line in ("enclosed volume: ", "relative density: ", "surface area: ", "thinnest wall: 1.1", "narrowest channel: ",
                 "bodies: 3"):
        assert line in said, said
    assert " ± " in said and " mm^3" in said


def test_the_solid_report_and_model_units_without_a_cell_size(tmp_path: Path, capsys) -> None:
    _, said, data = export(tmp_path, capsys, "solid.stl", *SOLID)
    assert data is not None and data["units"]["length"] == "units" and "model units" in data["unit_note"]
    assert "model units" in said and " mm" not in said
    wall = data["thinnest_wall"]
    # The narrowest neck of f > 0.5 lies in the cell's face x = pi: cos y + cos z > 1.5, widest
    # across its diagonal, 2 sqrt(2) acos(0.75), which the refined rays find.
    assert wall is not None and wall["length"] == pytest.approx(2 * np.sqrt(2) * np.arccos(0.75), rel=1e-4)
    start, end = np.array(wall["start"]), np.array(wall["end"])
    assert np.allclose(REFERENCE["schwarz"](*np.stack([start, end]).T), 0.5, atol=1e-6)
    # The void between the solid's lobes runs out of the period cell: no channel closes inside it.
    assert data["narrowest_channel"] is None and "narrowest channel: none closes inside the box" in said
    assert data["bodies"] == 1 and data["volume"]["error"] < 0.005 * data["volume"]["value"]


def test_nozzle_refuses_a_wall_thinner_than_it_and_passes_a_thicker_one(tmp_path: Path, capsys) -> None:
    err = refused(tmp_path, capsys, "-o", str(tmp_path / "thin.stl"), "--report", str(tmp_path / "thin.json"), *SHEET,
                  "--cell-size", str(CELL), "--nozzle", "1.2")
    assert "--nozzle" in err and "1.11 mm" in err
    err = refused(tmp_path, capsys, "-o", str(tmp_path / "x.stl"), *SHEET, "--nozzle", "0.4")
    assert "--nozzle" in err and "--cell-size" in err
    err = refused(tmp_path, capsys, "-o", str(tmp_path / "x.stl"), "--surface", "gyroid", "--cell-size", "20",
                  "--nozzle", "0.4")
    assert "--nozzle" in err and "bare surface" in err
    for bad in ("0", "-1", "nan", "inf"):
        assert "--nozzle" in refused(tmp_path, capsys, "-o", str(tmp_path / "x.stl"), *SHEET, "--cell-size", "20",
                                     "--nozzle", bad)
    _, said, data = export(tmp_path, capsys, "ok.stl", *SHEET, "--cell-size", str(CELL), "--nozzle", "0.4")
    assert data is not None and data["thinnest_wall"]["length"] > 0.4


def test_min_body_drops_the_slivers_the_box_cuts_off(tmp_path: Path, capsys) -> None:
    out, said, data = export(tmp_path, capsys, "kept.stl", *SHEET, "--cell-size", str(CELL), "--min-body", "1")
    assert data is not None and data["bodies"] == 1 and data["dropped_bodies"]["count"] == 2
    assert 0.2 < data["dropped_bodies"]["volume"] < 0.4  # two corner pieces of about 0.15 mm^3
    assert "dropped 2 bodies smaller than --min-body 1 mm^3" in said and "1 body)" in said
    defects = check_file(out)
    assert defects.problems() == {} and defects.volume > 0
    _, said, data = export(tmp_path, capsys, "units.stl", *SHEET, "--min-body", "0.001")
    assert data is not None and data["bodies"] == 3  # 0.0046 cubic units each: kept
    _, said, data = export(tmp_path, capsys, "units2.stl", *SHEET, "--min-body", "0.01")
    assert data is not None and data["bodies"] == 1 and "units^3" in said


def test_3mf_needs_a_cell_size_and_the_report_is_never_the_mesh_or_an_input(tmp_path: Path, capsys) -> None:
    err = refused(tmp_path, capsys, "-o", str(tmp_path / "x.3mf"), *SHEET)
    assert "3MF is in millimetres" in err and "--cell-size" in err
    err = refused(tmp_path, capsys, "-o", str(tmp_path / "x.stl"), "--report", str(tmp_path / "x.stl"), *SHEET)
    assert "--report" in err
    picture = tmp_path / "in.png"
    assert raymarch(["render", *SHEET, "--size", "32x24", "-o", str(picture)]) == 0
    capsys.readouterr()
    err = refused(tmp_path, capsys, "-o", str(tmp_path / "y.stl"), "--from-png", str(picture), "--report", str(picture))
    assert "--report" in err


def test_the_report_of_a_bare_surface_gives_its_area_only(tmp_path: Path, capsys) -> None:
    _, said, data = export(tmp_path, capsys, "open.stl", "--surface", "gyroid")
    assert data is not None and not data["closed"] and "volume" not in data and "thinnest_wall" not in data
    assert data["area"]["value"] > 0 and "open surface" in said


def _slicer() -> str | None:
    exe = shutil.which("prusa-slicer")
    if exe is None:
        message = "prusa-slicer is not installed (apt-get install prusa-slicer)"
        if IN_CI:
            pytest.fail(f"{message}: CI must have it")
        pytest.skip(message)
    if shutil.which("admesh") is None:
        if IN_CI:
            pytest.fail("admesh is not installed (apt-get install admesh): CI must have it")
        pytest.skip("admesh is not installed (apt-get install admesh)")
    return exe


@pytest.mark.parametrize("scene", [SHEET, SOLID], ids=["gyroid sheet", "schwarz solid"])
def test_prusa_slicer_slices_the_mesh_with_nothing_to_repair(tmp_path: Path, capsys, scene: tuple[str, ...]) -> None:
    exe = _slicer()
    mesh, _, data = export(tmp_path, capsys, "part.stl", *scene, "--cell-size", str(CELL))
    assert data is not None
    info = subprocess.run([exe, "--info", str(mesh)], capture_output=True, text=True, timeout=300)
    assert info.returncode == 0, info.stderr
    text = info.stdout
    assert "manifold = yes" in text, text
    for repaired in ("open_edges", "degenerate_facets", "edges_fixed", "facets_removed", "facets_added",
                     "facets_reversed", "backwards_edges"):
        assert repaired not in text, text
    assert f"number_of_parts =  {data['bodies']}" in text, text
    assert float(text.split("volume = ")[1].split()[0]) == pytest.approx(data["volume"]["value"], rel=2e-3)
    gcode = tmp_path / "part.gcode"
    sliced = subprocess.run([exe, "--export-gcode", "--output", str(gcode), str(mesh)], capture_output=True, text=True,
                            timeout=300)
    log = sliced.stdout + sliced.stderr
    assert sliced.returncode == 0, log
    assert "Slicing result exported" in log, log
    for word in ("repair", "errors fixed", "error", "warning", "manifold"):
        assert word not in log.lower().replace("[trace]", ""), log
    lines = gcode.read_text().splitlines()
    assert sum(line.startswith("G1 ") for line in lines) > 1000
    assert any(line.startswith(";LAYER_CHANGE") for line in lines)
    found = admesh_report(mesh)
    assert found is not None
    assert all(found[k] == 0 for k in ("Degenerate facets", "Edges fixed", "Facets removed", "Facets added",
                                       "Facets reversed", "Backwards edges", "Normals fixed")), found
    assert found["Number of parts"] == data["bodies"]
