"""The mesh export bench (raymarch.bench.export): its phases add up to the whole, at a small grid."""

from __future__ import annotations

import pytest

pytest.importorskip("skimage")


def test_the_export_bench_times_each_phase() -> None:
    from raymarch.bench.export import bench_export, main

    run = bench_export(24)
    assert run["resolution"] == 24 and run["triangles"] > 1000
    phases = ("sample_s", "mesh_s", "check_s", "measure_s", "write_and_rest_s")
    assert all(run[k] >= 0.0 for k in phases)
    assert abs(sum(run[k] for k in phases) - run["total_s"]) < 1e-9
    assert main(["16"]) == 0
