"""How much work one picture may ask for: samples traced, and memory to hold them.

A picture of W x H pixels with ``--ssaa N`` traces W x H x N^2 samples; at most
:data:`MAX_SAMPLES` (2^28, e.g. 16384 x 16384 once, or 4096 x 4096 with N = 4) are taken. The
arrays that hold the picture on the host take about :func:`bytes_needed`; where the free memory
can be read (``MemAvailable`` in /proc/meminfo, else ``os.sysconf``), a picture that would not
fit is refused before any work.
"""

from __future__ import annotations

import os

from .errors import ParameterError

#: Samples one picture may trace (width x height x ssaa^2).
MAX_SAMPLES = 1 << 28
#: Host bytes per pixel: a pass read back as float32 RGBA, and with supersampling the float64
#: sums and their temporaries; without it, the 8-bit or float32 outputs.
BYTES_PER_PIXEL_SSAA = 160
BYTES_PER_PIXEL = 64


def bytes_needed(size: tuple[int, int], ssaa: int = 1) -> int:
    """About how many bytes of host memory a picture of ``size`` takes while it is drawn."""
    width, height = size
    return width * height * (BYTES_PER_PIXEL_SSAA if ssaa > 1 else BYTES_PER_PIXEL)


def available_memory() -> int | None:
    """Bytes of memory this process could still take, or None where that cannot be read."""
    try:
        with open("/proc/meminfo", "rb") as handle:
            for line in handle:
                if line.startswith(b"MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return None


def check_budget(size: tuple[int, int], ssaa: int = 1, available: int | None = None) -> None:
    """Refuse, with one line, a picture of ``size`` and ``ssaa`` that traces more than
    :data:`MAX_SAMPLES` samples or needs more memory than is ``available`` (read from the
    system when not given)."""
    width, height = size
    samples = width * height * ssaa * ssaa
    if samples > MAX_SAMPLES:
        raise ParameterError("size", f"{width}x{height} with --ssaa {ssaa} is {samples:,} samples, more than the "
                                     f"{MAX_SAMPLES:,} (2^28) one picture may trace; lower --size or --ssaa")
    need = bytes_needed(size, ssaa)
    free = available_memory() if available is None else available
    if free is not None and need > free:
        raise ParameterError("size", f"{width}x{height} with --ssaa {ssaa} needs about {need / 2**30:.1f} GiB of memory "
                                     f"and {free / 2**30:.1f} GiB is available; lower --size")
