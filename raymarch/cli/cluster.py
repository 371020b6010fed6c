"""Options for running across machines: which chunk of an animation's frames this process
renders (``--chunk-index I --chunk-count N``, by default from a Slurm job array or a Kubernetes
Indexed Job), and which GPU it renders on (``--egl-device N``).

Chunk I of N is frames floor(I F / N) .. floor((I + 1) F / N) - 1 of the F frames
(:func:`raymarch.model.animation.chunk_span`): contiguous, non-overlapping, covering every frame
once whatever N is. Where the options are not given they are read from the environment:

* Slurm job arrays: I = (SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN) / SLURM_ARRAY_TASK_STEP,
  N = SLURM_ARRAY_TASK_COUNT (so ``--array=1-8`` and ``--array=0-14:2`` both give chunks 0..7 of 8);
* Kubernetes Indexed Jobs: I = JOB_COMPLETION_INDEX, N = RAYMARCH_CHUNK_COUNT (:data:`COUNT_VARIABLE`,
  which the Job sets to its ``completions``; Kubernetes does not pass that on by itself). The
  index alone, without the count, is left alone: an Indexed Job may be running raymarch for
  some other reason.

An explicit ``--range`` wins over chunks read from the environment (a script that computes its
own ranges inside a job array keeps working); beside ``--chunk-index`` or ``--chunk-count`` it is
refused.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass
from typing import Any, Mapping

from ..gl.context import MAX_DEVICE
from ..model.animation import chunk_span
from ..model.errors import ParameterError, UsageError
from .limits import MAX_FRAMES, whole

#: The environment variable that gives the number of chunks beside Kubernetes' JOB_COMPLETION_INDEX.
COUNT_VARIABLE = "RAYMARCH_CHUNK_COUNT"


def parse_count(text: str) -> int:
    """A whole number, at least 0 (the checks that need more say so)."""
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is negative")
    return value


def parse_device(text: str) -> int:
    """``--egl-device``: an EGL device index 0..MAX_DEVICE."""
    value = parse_count(text)
    if value > MAX_DEVICE:
        raise argparse.ArgumentTypeError(f"{text!r} is outside 0..{MAX_DEVICE}")
    return value


def add_device_option(parser: Any) -> None:
    """``--egl-device N``: render on the N-th EGL device (GPU) of the machine."""
    parser.add_argument("--egl-device", type=parse_device, metavar="N",
                        help="render on EGL device N (the N-th GPU, counting from 0; implies the EGL backend); "
                             "GLCONTEXT_DEVICE_INDEX in the environment overrides it")


def add_chunk_options(parser: Any) -> None:
    """``--chunk-index I`` and ``--chunk-count N``."""
    parser.add_argument("--chunk-index", type=parse_count, metavar="I",
                        help="render chunk I (from 0) of the --chunk-count contiguous slices of the frames "
                             "(default: from a Slurm array task or a Kubernetes Indexed Job)")
    parser.add_argument("--chunk-count", type=whole(1, MAX_FRAMES), metavar="N",
                        help="split the frames into N contiguous chunks (default: SLURM_ARRAY_TASK_COUNT, "
                             f"or {COUNT_VARIABLE} beside JOB_COMPLETION_INDEX)")


@dataclass(frozen=True)
class Chunk:
    """Chunk ``index`` of ``count``; ``source`` says where it came from (for messages)."""

    index: int
    count: int
    source: str

    def span(self, frames: int) -> tuple[int, int]:
        """Its frames START..STOP-1 of ``frames``."""
        return chunk_span(self.index, self.count, frames)


def _integer(env: Mapping[str, str], name: str) -> int | None:
    text = env.get(name, "").strip()
    if not text:
        return None
    try:
        return int(text)
    except ValueError:
        raise UsageError(f"{name}={text[:40]!r} in the environment is not a whole number") from None


def environment_chunk(env: Mapping[str, str], count_given: bool = False) -> tuple[int | None, int | None, str]:
    """(index, count, source) from a Slurm job array or a Kubernetes Indexed Job; Nones where
    neither is set. JOB_COMPLETION_INDEX counts only beside RAYMARCH_CHUNK_COUNT (or an explicit
    ``--chunk-count``, ``count_given``): alone, it belongs to some other use of an Indexed Job."""
    task = _integer(env, "SLURM_ARRAY_TASK_ID")
    if task is not None:
        low = _integer(env, "SLURM_ARRAY_TASK_MIN") or 0
        step = _integer(env, "SLURM_ARRAY_TASK_STEP")
        count = _integer(env, "SLURM_ARRAY_TASK_COUNT")
        if step is None:
            step = 1  # not set: Slurm's own default step
        elif step < 1:  # never read as 1: an array's grid with another step would put tasks in the wrong chunks
            raise UsageError(f"SLURM_ARRAY_TASK_STEP={step} in the environment is outside 1..inf (an array's step); "
                             "give --chunk-index and --chunk-count")
        if (task - low) % step:
            raise UsageError(f"SLURM_ARRAY_TASK_ID={task} is not on the array's grid (min {low}, step {step}); "
                             "give --chunk-index and --chunk-count")
        return (task - low) // step, count, "the Slurm array task"
    count = _integer(env, COUNT_VARIABLE)
    index = _integer(env, "JOB_COMPLETION_INDEX") if count is not None or count_given else None
    if index is not None:
        return index, count, f"the Kubernetes job completion index and {COUNT_VARIABLE}"
    return None, count, COUNT_VARIABLE


def chunk_from(args: argparse.Namespace, env: Mapping[str, str] | None = None) -> Chunk | None:
    """The chunk the options (or else the environment) ask for, or None for all frames. Refuses
    an explicit chunk beside ``--range``; an explicit ``--range`` overrides the environment's."""
    env = os.environ if env is None else env
    explicit = args.chunk_index is not None or args.chunk_count is not None
    if explicit and args.range is not None:
        option = "--chunk-index" if args.chunk_index is not None else "--chunk-count"
        raise UsageError(f"{option}: a chunk is a range of frames of its own; give --range or the chunk, not both")
    index, count, source = args.chunk_index, args.chunk_count, "--chunk-index/--chunk-count"
    if args.range is None and (index is None or count is None):
        env_index, env_count, env_source = environment_chunk(env, count_given=count is not None)
        if index is None and count is None and env_index is None and env_count is None:
            return None
        index = env_index if index is None else index
        count = env_count if count is None else count
        source = source if explicit else env_source
        if index is None or count is None:
            missing = "--chunk-index (or SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX)" if index is None else \
                f"--chunk-count (or SLURM_ARRAY_TASK_COUNT, {COUNT_VARIABLE})"
            raise UsageError(f"a chunk needs its index and the number of chunks; give {missing}")
    elif index is None or count is None:
        return None
    if not 1 <= count <= MAX_FRAMES:  # a chunk holds at least a frame: more chunks than that are no work
        raise ParameterError("chunk-count", f"{count} chunks is outside 1..{MAX_FRAMES} (from {source})")
    if not 0 <= index < count:
        raise ParameterError("chunk-index", f"{index} is outside 0..{count - 1} (from {source}; chunks count from 0)")
    return Chunk(index, count, source)
