"""When the window traces what, without GL: previews while things move, then the full frame in strips.

While the camera or a parameter moves, frames are traced at a reduced resolution (chosen to
keep about :data:`PREVIEW_BUDGET_S` per frame) and stretched over the window; once input has
stopped for :data:`SETTLE_S`, the full-resolution frame is traced in strips of rows of about
:data:`REFINE_BUDGET_S` each, between which input is still read, and shown when complete.

:class:`Scheduler` decides each step's :class:`Frame` from a key (what the picture depends
on: the controller's version and the framebuffer size) and is told how long each draw took;
the viewer does the drawing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

#: Seconds a reduced-resolution frame should take; its resolution follows the measured cost.
PREVIEW_BUDGET_S = 1.0 / 30.0
#: Seconds of full-resolution tracing between two looks at the input while refining.
REFINE_BUDGET_S = 0.05
MIN_PREVIEW_SCALE = 1.0 / 8.0
#: The preview's scale before any frame has been timed.
FIRST_PREVIEW_SCALE = 0.25
#: No change for this long (seconds): the picture is refined to full resolution.
SETTLE_S = 0.15


@dataclass
class FrameStats:
    """What the last traced frame was, for the overlay and for timing."""

    kind: str = ""            # "full", "preview" or "refine"
    size: tuple[int, int] = (0, 0)
    trace_ms: float = 0.0     # tracing time of the last traced frame (or strip total)
    frames: int = 0           # frames put on the screen
    frame_ms: float = 0.0     # smoothed time between frames put on the screen

    def presented(self, gap_ms: float | None) -> None:
        """Count a frame put on the screen ``gap_ms`` after the one before (None: the first)."""
        if gap_ms is not None:
            self.frame_ms = gap_ms if not self.frames else 0.8 * self.frame_ms + 0.2 * gap_ms
        self.frames += 1


@dataclass(frozen=True)
class Work:
    """One draw: the picture of ``size`` pixels into ``viewport`` (x, y, width, height, GL rows
    from the bottom) of the ``full`` or ``preview`` canvas. A ``strip`` is some rows of the full
    frame."""

    kind: str                            # "full", "preview" or "strip"
    size: tuple[int, int]
    viewport: tuple[int, int, int, int]

    @property
    def canvas(self) -> str:
        """Which canvas the draw goes into: "full" or "preview"."""
        return "preview" if self.kind == "preview" else "full"

    @property
    def pixels(self) -> int:
        """How many pixels the draw traces."""
        return self.viewport[2] * self.viewport[3]


@dataclass(frozen=True)
class Frame:
    """What one step does for ``key``: trace ``work`` (None: nothing), then show the result.

    ``kind`` is "full" (a full-resolution frame was asked for), "show" (the full frame is there:
    show it again), "preview" or "strip"."""

    kind: str
    key: Any
    work: Work | None


class Scheduler:
    """The state of the preview and of the full frame, and the measured cost of a pixel.

    ``preview_scale`` fixes the preview's resolution (a fraction in [MIN_PREVIEW_SCALE, 1]);
    None follows the cost so that a preview takes about PREVIEW_BUDGET_S.
    """

    def __init__(self, preview_scale: float | None = None) -> None:
        self.preview_scale = preview_scale
        self.stats = FrameStats()
        self.cost_per_pixel: float | None = None  # seconds per traced pixel of a moving frame, smoothed
        self.refine_cost: float | None = None     # the same for the still frame (more occlusion directions)
        self.full_key: Any = None      # the key the full canvas holds
        self.preview_key: Any = None   # the key the preview canvas holds
        self.preview_extent = (1, 1)   # the corner of the preview canvas it fills
        self.refine_key: Any = None    # the key whose full frame is being traced in strips
        self.refine_rows = 0           # rows of the full canvas traced for refine_key
        self.refine_ms = 0.0

    # -- canvases --------------------------------------------------------------------------------
    def lost_full(self) -> None:
        """The full canvas was made again: it holds nothing."""
        self.full_key = self.refine_key = None

    def lost_preview(self) -> None:
        """The preview canvas was made again: it holds nothing."""
        self.preview_key = None

    def refined(self, key: Any, height: int) -> int | None:
        """Percent of the full frame of ``key`` traced so far while it is refined, else None."""
        if self.full_key != key and self.refine_key == key and self.refine_rows:
            return 100 * self.refine_rows // max(height, 1)
        return None

    # -- deciding --------------------------------------------------------------------------------
    @staticmethod
    def moving(animating: bool, idle_for: float) -> bool:
        """Whether the picture is still changing: moving by itself, or changed less than SETTLE_S ago."""
        return animating or idle_for < SETTLE_S

    def plan(self, key: Any, size: tuple[int, int], *, full: bool = False, capture: bool = False,
             moving: bool = False, redraw: bool = False) -> Frame | None:
        """The step for ``key`` on a framebuffer of ``size``; None when there is nothing to do.

        ``full`` traces the full frame now; ``capture`` needs the full frame (traced only if the
        full canvas does not hold it); ``moving`` asks for a preview; ``redraw`` shows the full
        frame again although nothing changed (the overlay or the window needs drawing).
        """
        if full or capture:
            return self.full_frame(key, size, retrace=full)
        if self.full_key == key:
            return Frame("show", key, None) if redraw else None
        if moving or self.preview_key != key:
            return Frame("preview", key, self.preview_work(size))
        return Frame("strip", key, self.strip_work(key, size))

    def full_frame(self, key: Any, size: tuple[int, int], retrace: bool = False) -> Frame:
        """The full frame of ``key``, traced if the full canvas does not hold it (or ``retrace``)."""
        return Frame("full", key, self.full_work(size) if retrace or self.full_key != key else None)

    def full_work(self, size: tuple[int, int]) -> Work:
        """The whole frame at full resolution."""
        return Work("full", size, (0, 0, *size))

    def preview_size(self, size: tuple[int, int]) -> tuple[int, int]:
        """The reduced resolution for moving frames on a framebuffer of ``size``: a fixed
        ``preview_scale``, or the one whose measured cost fits PREVIEW_BUDGET_S."""
        width, height = size
        if self.preview_scale is not None:
            scale = self.preview_scale
        elif self.cost_per_pixel is None:
            scale = FIRST_PREVIEW_SCALE
        else:
            scale = math.sqrt(PREVIEW_BUDGET_S / (self.cost_per_pixel * width * height))
        scale = min(max(scale, MIN_PREVIEW_SCALE), 1.0)
        scale = max(round(scale * 16) / 16, MIN_PREVIEW_SCALE)  # steady sizes, not one per frame
        return max(1, round(width * scale)), max(1, round(height * scale))

    def preview_work(self, size: tuple[int, int]) -> Work:
        """A preview in the corner of the preview canvas (no reallocation per size); the full
        frame where the preview would be as large."""
        small = self.preview_size(size)
        if small == size:
            return self.full_work(size)
        return Work("preview", small, (0, 0, *small))

    def strip_work(self, key: Any, size: tuple[int, int]) -> Work:
        """The next strip of rows of the full frame of ``key``, about REFINE_BUDGET_S of tracing.

        Strips go from the top down (GL rows count from the bottom). Full-image pixel coordinates
        come from gl_FragCoord, which already counts the viewport's offset: a strip holds the same
        pixels as a whole-frame draw.
        """
        width, height = size
        if self.refine_key != key:
            self.refine_key, self.refine_rows, self.refine_ms = key, 0, 0.0
        cost = self.refine_cost or self.cost_per_pixel or 1e-6
        rows = int(min(max(REFINE_BUDGET_S / (cost * width), 1), height - self.refine_rows))
        return Work("strip", size, (0, height - self.refine_rows - rows, width, rows))

    # -- after drawing ---------------------------------------------------------------------------
    def finished(self, frame: Frame, elapsed: float) -> None:
        """``frame``'s work was drawn in ``elapsed`` seconds (the GPU done): record what the
        canvases now hold and what a pixel costs, a moving frame's and a still one's apart (the
        still one traces more directions of occlusion)."""
        work = frame.work
        if work is None:
            return
        cost = elapsed / max(work.pixels, 1)
        if frame.kind == "preview":
            self.cost_per_pixel = cost if self.cost_per_pixel is None else 0.7 * self.cost_per_pixel + 0.3 * cost
        else:
            self.refine_cost = cost if self.refine_cost is None else 0.7 * self.refine_cost + 0.3 * cost
        if work.kind == "full":
            self.full_key = self.refine_key = frame.key
            self.refine_rows = work.size[1]
            self.stats.kind, self.stats.size, self.stats.trace_ms = "full", work.size, 1e3 * elapsed
            if frame.kind == "preview":  # the preview was full resolution: the preview canvas is stale
                self.preview_key = None
        elif work.kind == "preview":
            self.preview_key, self.preview_extent = frame.key, work.size
            self.stats.kind, self.stats.size, self.stats.trace_ms = "preview", work.size, 1e3 * elapsed
        else:
            self.refine_rows += work.viewport[3]
            self.refine_ms += 1e3 * elapsed
            if self.refine_rows >= work.size[1]:
                self.full_key = frame.key
                self.stats.kind, self.stats.size, self.stats.trace_ms = "full", work.size, self.refine_ms

    def rows_shown(self, frame: Frame, height: int) -> int:
        """How many rows of the full canvas, from the top, go on the screen after ``frame`` (the
        preview, if there is one, under the rest)."""
        if self.full_key == frame.key:
            return height
        return self.refine_rows if frame.kind == "strip" else 0
