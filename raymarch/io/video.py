"""MP4 output: H.264 through the ffmpeg that the optional imageio-ffmpeg package brings."""

from __future__ import annotations

import subprocess
import tempfile
from fractions import Fraction
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..model.errors import install_hint
from .encoders import MP4, FileSink
from .files import OutputError

VIDEO_EXTRA = install_hint("video", "imageio-ffmpeg")
DEFAULT_CRF = 18


def check_video_support() -> str:
    """The ffmpeg executable imageio-ffmpeg brings, or an OutputError saying how to get it."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise OutputError("-o", f"writing MP4 needs the optional imageio-ffmpeg package: {VIDEO_EXTRA}") from None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception as error:  # RuntimeError when no binary is found
        raise OutputError("-o", f"imageio-ffmpeg found no ffmpeg to run ({error}); {VIDEO_EXTRA}") from None



class Mp4Sink(FileSink):
    """H.264 MP4 (yuv420p) through the ffmpeg that imageio-ffmpeg brings; frames are piped to
    it as raw RGB. Odd sizes are padded by one pixel (yuv420p needs even ones)."""

    kind = MP4

    def __init__(self, path: Path, fps: float, crf: int = DEFAULT_CRF, preset: str = "medium") -> None:
        super().__init__(path, fps)
        self.crf = crf
        self.preset = preset
        self._process: subprocess.Popen | None = None
        self._log: Any = None

    def open(self, size: tuple[int, int], indices: Sequence[int]) -> None:
        """Start ffmpeg writing the temporary file, frames of ``size`` piped to it."""
        executable = check_video_support()
        super().open(size, indices)
        self.close_file()  # ffmpeg writes the temporary itself
        width, height = self.size
        rate = Fraction(self.fps).limit_denominator(1001)
        command = [
            executable, "-hide_banner", "-loglevel", "error", "-y",
            "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width + width % 2}x{height + height % 2}",
            "-framerate", f"{rate.numerator}/{rate.denominator}", "-i", "-", "-an",
            "-c:v", "libx264", "-preset", self.preset, "-crf", str(self.crf), "-pix_fmt", "yuv420p",
            "-movflags", "+faststart", "-f", "mp4", str(self.temporary),
        ]
        self._log = tempfile.TemporaryFile()
        try:  # its own session: Ctrl-C goes to us, and we stop ffmpeg
            self._process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                             stderr=self._log, start_new_session=True)
        except OSError as error:
            raise OutputError("-o", f"cannot run ffmpeg ({error.strerror or error}); {VIDEO_EXTRA}") from None

    def prepare(self, frame: Any, rgb: np.ndarray) -> bytes:
        """The frame as raw RGB bytes, padded to even sides."""
        height, width = rgb.shape[:2]
        if width % 2 or height % 2:
            rgb = np.pad(rgb, ((0, height % 2), (0, width % 2), (0, 0)), mode="edge")
        return np.ascontiguousarray(rgb).tobytes()

    def write(self, index: int, payload: bytes) -> None:
        """Pipe one frame to ffmpeg."""
        assert self._process is not None and self._process.stdin is not None
        try:
            self._process.stdin.write(payload)
        except (BrokenPipeError, OSError):
            self._process.wait()
            raise OutputError("-o", f"cannot write {self.path}: ffmpeg stopped ({self._ffmpeg_said()})") from None

    def _ffmpeg_said(self) -> str:
        if self._log is None:
            return "no message"
        self._log.seek(0)
        lines = [line.strip() for line in self._log.read().decode(errors="replace").splitlines() if line.strip()]
        return lines[-1] if lines else f"exit status {self._process.returncode if self._process else '?'}"

    def finish(self) -> Path:
        """Close ffmpeg's input, wait for it, and rename the file onto its target."""
        process = self._process
        if process is not None:
            try:
                process.stdin.close()  # type: ignore[union-attr]
            except OSError:
                pass
            if process.wait() != 0:
                message = self._ffmpeg_said()
                self.abort()
                raise OutputError("-o", f"cannot write {self.path}: ffmpeg failed ({message})")
            self._process = None
        if self._log is not None:
            self._log.close()
            self._log = None
        return super().finish()

    def abort(self) -> None:
        """Stop ffmpeg and remove the temporary file."""
        process, self._process = self._process, None
        if process is not None:
            try:
                process.kill()
            except OSError:
                pass
            process.wait()
            for stream in (process.stdin,):
                try:
                    stream.close()  # type: ignore[union-attr]
                except (OSError, AttributeError, ValueError):
                    pass
        if self._log is not None:
            self._log.close()
            self._log = None
        super().abort()


