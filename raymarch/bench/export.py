"""The mesh export bench: ``raymarch export-mesh`` of a gyroid sheet timed by phase (sampling,
meshing, the check as written, measuring, writing) and as a whole, at a resolution (256 in
docs/printing.md's numbers). Run it as ``python -m raymarch.bench.export [N] [--repeat R]``."""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any

from ..model.scene import Scene

__all__ = ["bench_export"]


def bench_export(resolution: int = 256, repeat: int = 1, backend: str = "auto") -> dict[str, Any]:
    """Seconds per phase and in all (the least of ``repeat`` runs) of meshing the gyroid sheet
    |f| < 0.3 in its period cell at ``resolution`` and writing it as a binary STL."""
    from ..printing.export import export_mesh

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


def main(argv: list[str] | None = None) -> int:
    """Print the bench as JSON."""
    parser = argparse.ArgumentParser(prog="python -m raymarch.bench.export", description=__doc__)
    parser.add_argument("resolution", type=int, nargs="?", default=256)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args(argv)
    print(json.dumps(bench_export(args.resolution, args.repeat), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
