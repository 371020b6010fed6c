"""Signals that end a run: SIGINT (Ctrl-C), SIGTERM (``kill``, a batch system cancelling the
job) and SIGHUP (the terminal closing) are all handled alike.

While :func:`signals_interrupt` is active each of them raises :class:`Interrupted` in the main
thread, a :class:`KeyboardInterrupt`, so the same clean-up runs whatever the signal:
temporaries removed (:func:`raymarch.io.files.atomic_path`), claims and locks released, the
frames already rendered kept; ``raymarch`` then exits with status 128 + the signal's number
(130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP). A signal that was ignored when the block
began (``nohup`` ignores SIGHUP, a shell's background job SIGINT) stays ignored, and a second
signal while the first one's clean-up runs does not cut that clean-up short.

A few steps must not be cut in two: a file created and not yet recorded as made would be left
behind. They run inside :func:`uninterrupted`, which holds a signal back until the step is done
and raises it then.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from typing import Any, Iterator

#: The signals that end a run cleanly.
SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))


class Interrupted(KeyboardInterrupt):
    """A run ended by signal ``signum``; ``exit_status`` is 128 + ``signum``."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum
        self.exit_status = 128 + signum
        self.name = signal.Signals(signum).name


def exit_status(error: BaseException) -> int:
    """The exit status of a run ended by ``error`` (a KeyboardInterrupt): 128 + its signal."""
    return int(getattr(error, "exit_status", 128 + signal.SIGINT))


class _State:
    """The main thread's: whether a signal has been raised, steps that hold signals back, and
    the signal held back."""

    raised = False
    holding = 0
    held: int | None = None


def _raise(signum: int) -> None:
    _State.raised = True
    raise Interrupted(signum)


def _interrupt(signum: int, frame: Any) -> None:
    if _State.raised:
        return  # the first one's clean-up is running: let it finish
    if _State.holding:
        _State.held = _State.held or signum
        return
    _raise(signum)


@contextmanager
def uninterrupted() -> Iterator[None]:
    """Hold back the signals of :func:`signals_interrupt` until the block is done (it should be
    short), then raise the first one; on other threads, which signals never interrupt, a no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _State.holding += 1
    try:
        yield
    finally:
        _State.holding -= 1
        if not _State.holding and _State.held is not None and not _State.raised:
            signum, _State.held = _State.held, None
            _raise(signum)


@contextmanager
def signals_interrupt() -> Iterator[None]:
    """Within the block, SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` (see the module);
    outside the main thread, where signals cannot be handled, nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = (_State.raised, _State.held)
    _State.raised, _State.held = False, None
    previous: dict[int, Any] = {}
    try:
        for signum in SIGNALS:
            try:
                if signal.getsignal(signum) is not signal.SIG_IGN:
                    previous[signum] = signal.signal(signum, _interrupt)
            except (ValueError, OSError):  # signals cannot be handled here
                break
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        _State.raised, _State.held = saved
