"""``raymarch animate --bench``: render-only time of a sweep against its time with PNG frames,
GIF and (with imageio-ffmpeg) MP4 output."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from ..gl.renderer import Renderer
from ..io.encoders import FOLDER, GIF, MP4
from ..io.files import OutputError
from ..io.pipeline import default_threads, deliver
from ..io.video import check_video_support
from ..model.animation import Animation
from ..model.tracing import Tracing
from .runner import Encoding, make_sink, rendered

BENCH_FRAMES = 120
BENCH_SIZE = (512, 512)


def run_bench(animation: Animation, fps: float, size: tuple[int, int] | None = None, *, tracing: Tracing,
              backend: str = "auto", ssaa: int = 1, encoding: Encoding = Encoding(), repeat: int = 2,
              device: int | None = None) -> int:
    """Render-only time of a sweep, and its total time with PNG frames, with GIF (and MP4).

    The modes take turns, ``repeat`` rounds of them, and each is reported by its fastest
    round: on a shared machine the slow rounds measure the neighbours, not raymarch. ``device``
    picks the EGL device."""
    indices = list(range(animation.frames))
    threads = encoding.threads or default_threads()
    depth = encoding.queue or 2 * threads + 2
    modes: list[tuple[str, str | None]] = [("render only", None), ("PNG frames", FOLDER), ("GIF", GIF)]
    try:
        check_video_support()
        modes.append(("MP4", MP4))
    except OutputError:
        pass
    times: dict[str, list[float]] = {label: [] for label, _ in modes}
    cpu: dict[str, list[float]] = {label: [] for label, _ in modes}
    written: dict[str, int] = {}
    with Renderer(backend=backend, tracing=tracing, device=device) as renderer:
        size = renderer.check_size(tuple(size or BENCH_SIZE))
        warm_up = sorted(set(indices[:: max(1, len(indices) // 8)]))
        for _ in rendered(renderer, animation, warm_up, size, ssaa):  # compile and warm up
            pass
        for _ in range(repeat):
            for label, kind in modes:
                with tempfile.TemporaryDirectory(prefix="raymarch-bench-") as scratch:
                    started, cpu_started = time.perf_counter(), time.process_time()
                    if kind is None:
                        for _ in rendered(renderer, animation, indices, size, ssaa):
                            pass
                    else:
                        path = Path(scratch) / ("frames" if kind == FOLDER else f"bench.{kind}")
                        if kind == FOLDER:
                            path.mkdir()
                        sink = make_sink(kind, path, fps, animation.frames, encoding, ssaa=ssaa, tracing=tracing,
                                         renderer_name=renderer.renderer_name)
                        deliver(sink, size, indices, rendered(renderer, animation, indices, size, ssaa),
                                threads=threads, depth=depth)
                    times[label].append(time.perf_counter() - started)
                    cpu[label].append(time.process_time() - cpu_started)
                    if kind is not None:
                        written[label] = (sum(p.stat().st_size for p in path.iterdir()) if kind == FOLDER
                                          else path.stat().st_size)
        name = renderer.renderer_name
    n = animation.frames
    base = min(times["render only"])
    print(f"raymarch animate --bench: {n} frames at {size[0]}x{size[1]}, {animation.describe()}, ssaa {ssaa}")
    print(f"machine: {name}, {os.cpu_count()} CPUs; {threads} encoder thread(s), queue {depth}, "
          f"PNG compress level {encoding.compress_level}; best of {repeat} round(s); "
          "CPU: this process, all its threads (not ffmpeg)")
    for label, _ in modes:
        best = min(times[label])
        line = f"  {label:<12} {best:8.2f} s  {n / best:6.1f} frames/s  CPU {min(cpu[label]):6.2f} s"
        if label != "render only":
            line += f"  {best / base:5.2f}x render only  {written[label] / 1e6:6.1f} MB"
        if repeat > 1:
            line += "  (rounds: " + ", ".join(f"{t:.2f}" for t in times[label]) + ")"
        print(line)
    return 0
