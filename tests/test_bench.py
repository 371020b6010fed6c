"""The benchmark runs and reports what it promises (its numbers are not asserted: speed is
measured by the benchmark, not by tests)."""

from __future__ import annotations

import json

from raymarch import cli
from raymarch.bench.tracers import SCENES
from raymarch.model.tracing import TRACERS


def test_bench_reports_every_tracer_on_every_scene(capsys):
    assert cli.main(["bench", "--json", "--size", "32x24", "--repeats", "1", "--sweep-frames", "2", "--grid", "24"]) == 0
    report = json.loads(capsys.readouterr().out)
    rows = {(r["scene"], r["tracer"]) for r in report["tracers"]}
    assert rows == {(s, t) for s in SCENES for t in (*TRACERS, "floor")}
    assert report["machine"]["gl_renderer"] and report["machine"]["cores"] >= 1
    for row in report["tracers"]:
        assert row["mean_steps"] >= 1 or row["scene"] == "cell"
        assert 0.0 <= row["capped"] <= 1.0 and row["ms_per_frame"] > 0
    sweep = report["sweep"]
    assert sweep["triangles_at_h1"] > 100
    assert sweep["raymarch_depth_error"] < sweep["mesh_depth_error"]


def test_bench_refuses_bad_counts(capsys):
    assert cli.main(["bench", "--repeats", "0"]) == 2
    assert "--repeats" in capsys.readouterr().err


def test_bench_reports_shading_beside_tracing_and_the_nodal_surfaces(capsys):
    assert cli.main(["bench", "--json", "--size", "32x24", "--repeats", "1", "--no-mesh"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert {r["scene"] for r in report["shading"]} == set(SCENES)
    for row in report["shading"]:
        assert row["trace_ms"] > 0 and row["shaded_ms"] > 0 and row["no_shadows_ms"] > 0
    surfaces = {r["surface"] for r in report["nodal"]}
    assert {"gyroid", "schwarz-d", "neovius", "iwp", "fischer-koch-s", "lidinoid", "split-p", "formula (20 terms)"} <= surfaces
    for row in report["nodal"]:
        assert row["p99_steps"] >= 1 and 0.0 <= row["capped"] <= 1.0 and row["median_depth_error"] < 1e-3
    assert next(r for r in report["nodal"] if r["surface"] == "formula (20 terms)")["terms"] >= 20
