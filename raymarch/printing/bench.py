"""The mesh export bench: ``raymarch export-mesh`` of a gyroid sheet timed by phase (sampling,
meshing, the check as written, measuring, writing) and as a whole, at a resolution (256 in
docs/printing.md's numbers): ``raymarch bench --export N``."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from ..model.scene import Scene
from .export import export_mesh

__all__ = ["bench_export"]


def bench_export(resolution: int = 256, repeat: int = 1, backend: str = "auto") -> dict[str, Any]:
    """Seconds per phase and in all (the least of ``repeat`` runs) of meshing the gyroid sheet
    |f| < 0.3 in its period cell at ``resolution`` and writing it as a binary STL."""
    scene = Scene(surface="gyroid", thickness=0.3, c=0.0)
    best: dict[str, Any] | None = None
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(max(1, repeat)):
            started = time.perf_counter()
            result = export_mesh(scene, Path(folder) / "gyroid.stl", resolution, backend=backend)
            total = time.perf_counter() - started
            run = {"resolution": resolution, "triangles": result.triangles, "total_s": total,
                   "sample_s": result.sample_seconds, "mesh_s": result.mesh_seconds, "check_s": result.check_seconds,
                   "measure_s": result.measure_seconds}
            run["write_and_rest_s"] = total - run["sample_s"] - run["mesh_s"] - run["check_s"] - run["measure_s"]
            if best is None or total < best["total_s"]:
                best = run
    assert best is not None
    return best


def report_export(run: dict[str, Any]) -> str:
    """The bench as a table: seconds per phase and in all."""
    rows = [("sample", run["sample_s"]), ("mesh", run["mesh_s"]), ("check as written", run["check_s"]),
            ("measure", run["measure_s"]), ("write and the rest", run["write_and_rest_s"]), ("total", run["total_s"])]
    lines = [f"export-mesh, gyroid sheet |f| < 0.3 at {run['resolution']}^3: {run['triangles']:,} triangles"]
    lines += [f"  {name:<20}{seconds:8.2f} s" for name, seconds in rows]
    return "\n".join(lines)
