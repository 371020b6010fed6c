"""The mesh export bench (raymarch bench --export N): its phases add up to the whole, at a small grid."""

from __future__ import annotations

import json

import pytest
from raymarch.cli.main import main as raymarch
from raymarch.printing.bench import bench_export

pytest.importorskip("skimage")


def test_the_export_bench_times_each_phase(capsys) -> None:
    run = bench_export(24)
    assert run["resolution"] == 24 and run["triangles"] > 1000
    phases = ("sample_s", "mesh_s", "check_s", "measure_s", "write_and_rest_s")
    assert all(run[k] >= 0.0 for k in phases)
    assert abs(sum(run[k] for k in phases) - run["total_s"]) < 1e-9
    assert raymarch(["bench", "--export", "16", "--repeats", "1", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)["export_mesh"]
    assert printed["resolution"] == 16 and printed["triangles"] > 100
    assert raymarch(["bench", "--export", "16", "--repeats", "1"]) == 0
    assert "total" in capsys.readouterr().out
    assert raymarch(["bench", "--export", "1"]) == 2
