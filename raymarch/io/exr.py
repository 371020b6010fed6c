"""AOVs as one OpenEXR file with named channels, the format compositors read.

OpenEXR comes from the ``OpenEXR`` package (the Academy Software Foundation's bindings), an
optional extra (``.venv/bin/pip install -e '.[exr]'`` from a clone). A scalar AOV is one channel named after it; a
vector AOV is a layer of channels (``normal.X``, ``normal.Y``, ``normal.Z``; ``uv.U``, ``uv.V``;
``curvature.mean``, ``curvature.gaussian``); the colour picture is ``R``, ``G``, ``B`` (and
``A``) in linear light. Everything is float32, NaN where a ray meets nothing.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from ..model.errors import install_hint
from .files import OutputError, atomic_path

EXR_EXTRA = install_hint("exr", "OpenEXR")

#: Channel names of the vector AOVs' components.
COMPONENTS: Mapping[str, tuple[str, ...]] = {
    "normal": ("X", "Y", "Z"),
    "uv": ("U", "V"),
    "curvature": ("mean", "gaussian"),
}


def check_exr_support() -> None:
    """Raise OutputError with the install line when the OpenEXR bindings are missing."""
    try:
        import OpenEXR  # noqa: F401
    except ImportError:
        raise OutputError("-o", f"writing .exr needs the OpenEXR bindings: {EXR_EXTRA}") from None


def channels_of(name: str, array: np.ndarray) -> dict[str, np.ndarray]:
    """The EXR channels of one AOV (or of the colour picture, ``color``, in linear light)."""
    data = np.ascontiguousarray(array, dtype=np.float32)
    if name == "color":
        return {key: np.ascontiguousarray(data[..., i]) for i, key in enumerate("RGBA"[: data.shape[-1]])}
    if data.ndim == 2:
        return {name: data}
    parts = COMPONENTS.get(name, tuple(str(i) for i in range(data.shape[-1])))
    return {f"{name}.{part}": np.ascontiguousarray(data[..., i]) for i, part in enumerate(parts)}


def write_exr(path: Path, layers: Mapping[str, np.ndarray]) -> Path:
    """Write ``layers`` (AOV name to array) as one ZIP-compressed float32 EXR, atomically."""
    check_exr_support()
    import OpenEXR

    channels: dict[str, np.ndarray] = {}
    for name, array in layers.items():
        channels.update(channels_of(name, array))
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic_path(path) as temporary:
        with OpenEXR.File(header, channels) as handle:
            handle.write(str(temporary))
    return Path(path)


def read_exr(path: Path) -> dict[str, np.ndarray]:
    """The channels of an EXR file by name (for tests and scripts)."""
    check_exr_support()
    import OpenEXR

    with OpenEXR.File(str(path)) as handle:
        return {name: np.asarray(channel.pixels) for name, channel in handle.channels().items()}
