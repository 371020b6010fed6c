"""``raymarch bench``: steps and frame times of each tracer, and raymarching against meshing."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from typing import Any

from ..bench.mesh import bench_sweep, check_mesh_support
from ..bench.shading import bench_nodal, bench_shading, report_shading
from ..bench.tracers import bench_tracers, report
from ..gl.context import BACKENDS
from ..model.errors import UsageError
from ..model.meshing import MAX_RESOLUTION as MAX_MESH_RESOLUTION
from ..printing.bench import bench_export, report_export
from .limits import MAX_FRAMES, MAX_REPEATS, MAX_RESOLUTION, MIN_RESOLUTION, whole
from .options import parse_size


def run_bench(args: argparse.Namespace) -> int:
    """Run the benchmarks the options ask for and print a table (or JSON)."""
    if not 1 <= args.repeats <= MAX_REPEATS:
        raise UsageError(f"--repeats: {args.repeats} is outside 1..{MAX_REPEATS}")
    if not 2 <= args.sweep_frames <= MAX_FRAMES:
        raise UsageError(f"--sweep-frames: {args.sweep_frames} is outside 2..{MAX_FRAMES}")
    if not MIN_RESOLUTION <= args.grid <= MAX_RESOLUTION:
        raise UsageError(f"--grid: {args.grid} is outside {MIN_RESOLUTION}..{MAX_RESOLUTION}")
    if args.export is not None:
        export = bench_export(args.export, args.repeats, args.backend)
        print(json.dumps({"export_mesh": export}, indent=2) if args.json else report_export(export))
        return 0
    results, info = bench_tracers(args.size, args.repeats, args.backend)
    shading = bench_shading(args.size, args.repeats, args.backend)
    nodal = bench_nodal(args.size, args.backend)
    sweep = None
    if not args.no_mesh:
        check_mesh_support()
        sweep = bench_sweep(args.size, args.sweep_frames, args.grid, args.backend)
    if args.json:
        print(json.dumps({"size": list(args.size), "machine": info, "tracers": [asdict(r) for r in results],
                          "shading": [asdict(r) for r in shading], "nodal": [asdict(r) for r in nodal],
                          "sweep": sweep}, indent=2))
    else:
        print(report(results, sweep, info, args.size) + "\n" + report_shading(shading, nodal))
    return 0


def register_command(commands: Any) -> None:
    """Add ``raymarch bench`` to the subcommands."""
    parser = commands.add_parser("bench", help="steps and frame times of each tracer; raymarching against meshing")
    parser.add_argument("--size", type=parse_size, default=(512, 512), metavar="WxH", help="frame size (default 512x512)")
    parser.add_argument("--repeats", type=whole(1, MAX_REPEATS), default=5,
                        help=f"timed frames per measurement, after one warm-up (median), 1..{MAX_REPEATS}")
    parser.add_argument("--sweep-frames", type=whole(2, MAX_FRAMES), default=12,
                        help=f"frames of the overshoot sweep for the meshing comparison, 2..{MAX_FRAMES}")
    parser.add_argument("--grid", type=whole(MIN_RESOLUTION, MAX_RESOLUTION), default=96,
                        help=f"marching-cubes grid, {MIN_RESOLUTION}..{MAX_RESOLUTION} "
                             "(96^3 gives about 70,000 triangles)")
    parser.add_argument("--no-mesh", action="store_true", help="skip the meshing comparison (needs scikit-image)")
    parser.add_argument("--export", type=whole(MIN_RESOLUTION, MAX_MESH_RESOLUTION), metavar="N",
                        help="time only export-mesh of a gyroid sheet at N grid points per side, by phase "
                             f"(the least of --repeats runs), {MIN_RESOLUTION}..{MAX_MESH_RESOLUTION}")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--backend", choices=list(BACKENDS), default="auto")
    parser.set_defaults(run=run_bench)
