"""``raymarch render --path-samples N [--seed S]``: path-traced stills (docs/math.md §8).

The options, the checks of what goes with them (each refusal one line naming the option), the
drawing with a progress bar, and what the PNG stores so that ``--from-png`` and the stored
command redraw the same bits.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..gl.pathtracer import PATH_AOVS, PathTracer
from ..gl.renderer import Renderer
from ..io.metadata import reproduce_command
from ..model.camera import Camera
from ..model.errors import UsageError
from ..model.pathtracing import PathTracing
from ..model.scene import Scene
from ..model.tracing import Tracing
from .limits import MAX_PATH_SAMPLES, MAX_SEED, whole

__all__ = ["add_path_options", "paths_from", "draw_paths", "picture_record"]


def add_path_options(parser: argparse.ArgumentParser) -> None:
    """``--path-samples`` and ``--seed``, both bounded when the options are parsed."""
    group = parser.add_argument_group("path tracing")
    group.add_argument("--path-samples", type=whole(1, MAX_PATH_SAMPLES), default=None, metavar="N",
                       help=f"path-trace the picture with N paths per pixel, 1..{MAX_PATH_SAMPLES}: diffuse and glossy "
                            "interreflection on the exact surface under the sky and the key light (instead of the "
                            "raster's shading and --ssaa); writes color (PNG) or depth (.npy)")
    group.add_argument("--seed", type=whole(0, MAX_SEED), default=None, metavar="S",
                       help=f"seed of the paths' random numbers, 0..{MAX_SEED} (default 0): one seed, one picture, bit "
                            "for bit")


def paths_from(args: argparse.Namespace) -> PathTracing | None:
    """The path tracing the options ask for (None without ``--path-samples``), after refusing
    what does not go with it; sets ``args.ssaa`` to 1 (a path-traced picture samples its pixels
    itself). ``--from-png`` restores a path-traced picture's samples and seed."""
    samples, seed = getattr(args, "path_samples", None), getattr(args, "seed", None)
    if samples is None:  # --seed, --ssaa and --ao-radius are raymarch.cli.rules' rows
        return None
    if getattr(args, "section", None) is not None:
        raise UsageError("--section draws the cut view with the raster renderer; it does not go with --path-samples")
    aovs = [name.strip() for name in str(args.aov).split(",") if name.strip()]
    if len(aovs) != 1 or aovs[0] not in PATH_AOVS:
        raise UsageError(f"--aov {args.aov}: --path-samples draws one of {', '.join(PATH_AOVS)}")
    if getattr(args, "output", None) is not None and Path(args.output).suffix.lower() == ".exr":
        raise UsageError(f"-o {args.output}: --path-samples writes color as a PNG or depth as a .npy, not an .exr")
    if getattr(args, "tracer", None) == "floor":
        raise UsageError("--tracer floor is the benchmark's cost floor; --path-samples needs a safe tracer")
    args.ssaa = 1
    return PathTracing(samples=samples, seed=0 if seed is None else seed)


def progress_bar(total: int, quiet: bool, samples: int) -> Any:
    """A tqdm bar of passes (one path per pixel of a tile each) on stderr, shown only on a
    terminal and when not ``quiet``."""
    from tqdm import tqdm

    disable = quiet or not (hasattr(sys.stderr, "isatty") and sys.stderr.isatty())
    return tqdm(total=total, unit="pass", desc=f"{samples} paths/pixel", disable=disable, file=sys.stderr,
                dynamic_ncols=True)


def draw_paths(renderer: Renderer, scene: Scene, camera: Camera, size: tuple[int, int], paths: PathTracing,
               aov: str = "color", quiet: bool = False) -> np.ndarray:
    """The path-traced ``aov`` drawn on ``renderer``'s context with its tracing settings."""
    with PathTracer(renderer.ctx, tracing=renderer.tracing) as tracer:
        if aov == "depth":
            return tracer.depth(scene, camera, size)
        with progress_bar(len(tracer.tiles(size)) * paths.samples, quiet, paths.samples) as bar:
            return tracer.color(scene, camera, size, paths, progress=bar.update)


def picture_record(scene: Scene, camera: Camera, size: tuple[int, int], tracing: Tracing,
                   paths: PathTracing | None, colorbar: str | None = None) -> dict[str, Any]:
    """What :func:`~raymarch.io.metadata.write_picture` takes beside the picture for a
    path-traced one (the samples, the seed and the command that draws it again, with its
    colour bar at ``colorbar``); nothing for a raster picture."""
    if paths is None:
        return {}
    return {"extra": {"path_samples": paths.samples, "seed": paths.seed},
            "command": reproduce_command(scene, camera, size, "color", 1, tracing, colorbar or "none", paths=paths)}
