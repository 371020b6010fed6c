"""Sweeps across many machines: chunks of the frames (--chunk-index/--chunk-count, or from Slurm
and Kubernetes), --egl-device, and examples/cluster/parallel.sh run through GNU parallel, whose
chunks must give a single run's pixels exactly."""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageSequence
from raymarch import cli
from raymarch.cli.cluster import chunk_from
from raymarch.gl.context import create_context
from raymarch.model.animation import chunk_span
from raymarch.model.errors import ParameterError, UsageError

ROOT = Path(__file__).resolve().parent.parent
PARALLEL = "/usr/bin/parallel"
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
TINY = ["--frames", "8", "--size", "16x12"]


@pytest.mark.parametrize("frames", [1, 7, 8, 100, 101])
@pytest.mark.parametrize("count", [1, 3, 4, 8, 13])
def test_chunks_cover_every_frame_once_in_order(frames, count):
    spans = [chunk_span(i, count, frames) for i in range(count)]
    assert spans[0][0] == 0 and spans[-1][1] == frames
    assert all(a[1] == b[0] for a, b in zip(spans, spans[1:]))  # contiguous, no overlap
    sizes = [stop - start for start, stop in spans]
    assert min(sizes) >= 0 and max(sizes) - min(sizes) <= 1


def test_chunk_span_refuses_bad_chunks():
    for index, count in ((0, 0), (4, 4), (-1, 4), (True, 2)):
        with pytest.raises(ParameterError):
            chunk_span(index, count, 10)


def args(index=None, count=None, range_=None) -> argparse.Namespace:
    return argparse.Namespace(chunk_index=index, chunk_count=count, range=range_)


def test_chunk_from_options_and_environment():
    assert chunk_from(args(), {}) is None
    assert chunk_from(args(2, 5), {}).span(10) == (4, 6)
    # Slurm: ids need not start at 0, and may step.
    slurm = {"SLURM_ARRAY_TASK_ID": "7", "SLURM_ARRAY_TASK_MIN": "1", "SLURM_ARRAY_TASK_STEP": "2",
             "SLURM_ARRAY_TASK_COUNT": "5"}
    chunk = chunk_from(args(), slurm)
    assert (chunk.index, chunk.count) == (3, 5) and "Slurm" in chunk.source
    with pytest.raises(UsageError, match="grid"):
        chunk_from(args(), {**slurm, "SLURM_ARRAY_TASK_ID": "4"})
    with pytest.raises(ParameterError, match="outside 0..4"):
        chunk_from(args(), {**slurm, "SLURM_ARRAY_TASK_STEP": "1"})  # id 7 - 1 = 6 of 5 chunks
    # Kubernetes: the completion index with the count raymarch is given.
    k8s = {"JOB_COMPLETION_INDEX": "3", "RAYMARCH_CHUNK_COUNT": "8"}
    assert (chunk_from(args(), k8s).index, chunk_from(args(), k8s).count) == (3, 8)
    assert chunk_from(args(), {"JOB_COMPLETION_INDEX": "3"}) is None  # the index alone is someone else's
    assert chunk_from(args(count=4), {"JOB_COMPLETION_INDEX": "3"}).index == 3
    with pytest.raises(UsageError, match="--chunk-index"):
        chunk_from(args(), {"RAYMARCH_CHUNK_COUNT": "8"})
    with pytest.raises(UsageError, match="--chunk-count"):
        chunk_from(args(index=1), {})
    # --range: beside an explicit chunk it is refused, over the environment's it wins.
    with pytest.raises(UsageError, match="not both"):
        chunk_from(args(0, 2, "0:4"), {})
    assert chunk_from(args(range_="0:4"), slurm) is None
    assert chunk_from(args(0, 1), slurm).span(9) == (0, 9)  # everything, inside a job array


def run_cli(*argv: str, cwd: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "raymarch.cli", *argv], cwd=cwd, capture_output=True, text=True,
                          timeout=120, env={**os.environ, **(env or {})})


def test_bad_chunks_and_devices_are_one_line(tmp_path, capsys):
    cases = [(["--chunk-index", "0", "--chunk-count", "2", "--range", "0:4"], 2, "not both"),
             (["--chunk-index", "2", "--chunk-count", "2"], 2, "--chunk-index: 2 is outside 0..1"),
             (["--chunk-count", "0", "--chunk-index", "0"], 2, "--chunk-count"),
             (["--chunk-index", "-1", "--chunk-count", "2"], 2, "--chunk-index"),
             (["--egl-device", "-1"], 2, "--egl-device"),
             (["--egl-device", "x"], 2, "--egl-device"),
             (["--egl-device", "0", "--backend", "osmesa"], 2, "--egl-device"),
             (["--egl-device", "99"], 2, "EGL device 99 is not there")]  # bad input: exit 2
    for extra, status, text in cases:
        assert cli.main(["animate", *TINY, "-o", str(tmp_path / "out"), "-q", *extra]) == status, extra
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and text in err, (extra, err)
    assert not (tmp_path / "out").exists()


def test_egl_device_zero_is_the_default_device(renderer):
    ctx = create_context("egl", device=0)
    try:
        with ctx:
            assert ctx.info["GL_RENDERER"] == renderer.renderer_name
    finally:
        ctx.release()
    with pytest.raises(ParameterError):
        create_context("egl", device=-1)
    with pytest.raises(ParameterError, match="not there"):  # a device the machine lacks is bad input
        create_context("auto", device=1000)


def test_empty_chunk_and_environment_chunk(tmp_path):
    done = run_cli("animate", "--frames", "2", "--size", "16x12", "-o", "out", "--chunk-index", "0", "--chunk-count", "3",
                   cwd=tmp_path)
    assert done.returncode == 0 and "has no frames" in done.stdout and not (tmp_path / "out").exists()
    slurm = {"SLURM_ARRAY_TASK_ID": "4", "SLURM_ARRAY_TASK_MIN": "1", "SLURM_ARRAY_TASK_COUNT": "4"}
    done = run_cli("animate", *TINY, "-o", "out", "-q", cwd=tmp_path, env=slurm)  # the last of 4 chunks
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["frame_00006.png", "frame_00007.png"]


def pixels(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


def test_parallel_chunks_equal_a_single_run(tmp_path):
    if not Path(PARALLEL).exists():
        if IN_CI:
            pytest.fail(f"{PARALLEL} is missing (Debian package parallel); CI must have it")
        pytest.skip(f"{PARALLEL} is missing (Debian package parallel)")
    single = tmp_path / "single"
    assert cli.main(["animate", *TINY, "-o", str(single), "-q"]) == 0
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
           "CHUNKS": "4", "JOBS": "2", "OUT": str(tmp_path / "sweep"), "STITCH": str(tmp_path / "sweep.png")}
    if shutil.which("raymarch", path=env["PATH"]) is None:
        pytest.skip("no raymarch script beside the interpreter")
    script = ROOT / "examples" / "cluster" / "parallel.sh"
    done = subprocess.run(["bash", str(script), *TINY], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    log = (tmp_path / "sweep.joblog").read_text().splitlines()
    assert len(log) == 5 and all(line.split("\t")[6] == "0" for line in log[1:])  # header + 4 chunks, exit 0
    frames = sorted(p.name for p in single.iterdir())
    assert frames == sorted(p.name for p in (tmp_path / "sweep").iterdir()) and len(frames) == 8
    for name in frames:
        assert np.array_equal(pixels(single / name), pixels(tmp_path / "sweep" / name)), name
    with Image.open(tmp_path / "sweep.png") as apng:
        stitched = [np.asarray(frame.convert("RGB")) for frame in ImageSequence.Iterator(apng)]
    assert len(stitched) == 8
    for name, frame in zip(frames, stitched):
        assert np.array_equal(pixels(single / name), frame), name
    # Again: the job log says every chunk finished, so none runs (the stitch is written again).
    again = subprocess.run(["bash", str(script), *TINY], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "sweep.joblog").read_text().splitlines() == log
