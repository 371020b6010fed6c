"""The frame pipeline: costly encoding in worker threads, writing in frame order on one thread.

Frames are made on the calling thread (the GL context is not thread-safe); a sink's
``prepare`` (PNG compression, GIF quantisation) runs in a pool of worker threads and its
``write`` on one writer thread, in frame order, behind a bounded queue: the next frame is
made while the last ones are written, and memory stays flat however long the run.
"""

from __future__ import annotations

import os
import queue
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..model.animation import Frame
from .encoders import FOLDER, Sink


def default_threads() -> int:
    """Encoder threads: the renderer (llvmpipe, or the GPU's driver) keeps a core busy."""
    return max(1, min(4, (os.cpu_count() or 2) - 1))


class Pipeline:
    """Hands frames to a sink: ``prepare`` in a pool of worker threads, ``write`` in frame order
    on one writer thread. At most ``depth`` frames wait between the renderer and the writer."""

    def __init__(self, sink: Sink, threads: int, depth: int, progress: Any = None) -> None:
        self.sink = sink
        self.progress = progress
        self.pool = ThreadPoolExecutor(max_workers=max(1, threads), thread_name_prefix="raymarch-encode")
        self.pending: queue.Queue = queue.Queue(maxsize=max(1, depth))
        self.failure: BaseException | None = None
        self.stopping = threading.Event()
        self.written = 0
        self.writer = threading.Thread(target=self._drain, name="raymarch-writer", daemon=True)
        self.writer.start()

    def submit(self, frame: Frame, rgb: np.ndarray) -> None:
        """Queue one frame; blocks while ``depth`` frames wait, raises what the writer raised."""
        self._check()
        self._put((frame.index, self.pool.submit(self.sink.prepare, frame, rgb)))

    def _put(self, item: Any) -> None:
        while True:
            self._check()
            try:
                self.pending.put(item, timeout=0.05)
                return
            except queue.Full:
                continue

    def _check(self) -> None:
        if self.failure is not None:
            raise self.failure

    def _drain(self) -> None:
        while True:
            item = self.pending.get()
            if item is None:
                return
            index, future = item
            if self.failure is not None or self.stopping.is_set():
                future.cancel()
                continue
            try:
                self.sink.write(index, future.result())
            except BaseException as error:  # handed to the main thread
                self.failure = error
                continue
            self.written += 1
            if self.progress is not None:
                self.progress.update(1)

    def close(self) -> None:
        """Every frame has been submitted: wait until the last one is written."""
        self._put(None)
        self.writer.join()
        self.pool.shutdown(wait=True)
        self._check()

    def abort(self, flush: bool = False) -> None:
        """Stop. With ``flush`` the frames already rendered are still written (a folder keeps
        them on Ctrl-C); otherwise what has not been written yet is dropped."""
        if not flush:
            self.stopping.set()
        while self.writer.is_alive():  # the writer cancels what is left, making room
            try:
                self.pending.put(None, timeout=0.05)
                break
            except queue.Full:
                continue
        self.writer.join(timeout=60)
        self.pool.shutdown(wait=True, cancel_futures=True)


def deliver(sink: Sink, size: tuple[int, int], indices: Sequence[int], frames: Iterable[tuple[Frame, np.ndarray]], *,
            threads: int | None = None, depth: int | None = None, progress: Any = None) -> Path:
    """Feed ``frames`` (made lazily, on this thread) through a :class:`Pipeline` into ``sink``."""
    threads = threads or default_threads()
    depth = depth or 2 * threads + 2
    pipeline: Pipeline | None = None
    try:  # one try from the sink's opening on: a signal between two steps still aborts the sink
        sink.open(size, indices)
        pipeline = Pipeline(sink, threads, depth, progress)
        for frame, rgb in frames:
            pipeline.submit(frame, rgb)
        pipeline.close()
        return sink.finish()
    except BaseException as error:
        if pipeline is not None:
            pipeline.abort(flush=isinstance(error, KeyboardInterrupt) and sink.kind == FOLDER)
        sink.abort()
        raise
