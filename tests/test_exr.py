"""AOVs as one OpenEXR file with named channels, read back and compared with the .npy AOVs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image
from raymarch.cli.main import main as raymarch
from raymarch.io.exr import read_exr

VIEW = ["--size", "40x30", "--surface", "gyroid", "--thickness", "0.2", "-q"]


def test_every_aov_in_one_exr_matches_the_npy_files(tmp_path: Path) -> None:
    out = tmp_path / "all.exr"
    assert raymarch(["render", *VIEW, "--aov", "depth,normal,side,shadow,ao,curvature,color", "-o", str(out)]) == 0
    channels = read_exr(out)
    assert {"depth", "normal.X", "normal.Y", "normal.Z", "side", "shadow", "ao", "curvature.mean",
            "curvature.gaussian"} <= set(channels)
    for aov in ("depth", "side", "shadow"):
        npy = tmp_path / f"{aov}.npy"
        assert raymarch(["render", *VIEW, "--aov", aov, "-o", str(npy)]) == 0
        expected = np.load(npy)
        assert np.array_equal(np.isnan(channels[aov]), np.isnan(expected))
        assert np.allclose(channels[aov], expected, equal_nan=True)
    normal = np.stack([channels[f"normal.{c}"] for c in "XYZ"], axis=-1)
    hit = np.isfinite(channels["depth"])
    assert np.allclose(np.linalg.norm(normal[hit], axis=-1), 1.0, atol=1e-4) and np.all(np.isnan(normal[~hit]))
    colour = channels["RGB"] if "RGB" in channels else np.stack([channels[c] for c in "RGB"], axis=-1)
    # Linear radiance, not clipped: a highlight and the rim may pass 1, as in any HDR file; shown
    # through the sRGB curve with clipping it is the PNG the same command writes.
    assert colour.dtype == np.float32 and 0.0 <= colour.min() and np.all(np.isfinite(colour))
    png = tmp_path / "color.png"
    assert raymarch(["render", *VIEW, "-o", str(png)]) == 0
    shown = np.clip(colour, 0.0, 1.0)
    srgb = np.where(shown <= 0.0031308, 12.92 * shown, 1.055 * shown ** (1.0 / 2.4) - 0.055) * 255.0
    assert np.max(np.abs(srgb - np.asarray(Image.open(png).convert("RGB"), dtype=np.float64))) <= 1.0


def test_several_aovs_need_an_exr(tmp_path: Path, capsys) -> None:
    assert raymarch(["render", *VIEW, "--aov", "depth,normal", "-o", str(tmp_path / "x.npy")]) == 2
    assert ".exr" in capsys.readouterr().err
    assert raymarch(["render", *VIEW, "--aov", "depth,bogus", "-o", str(tmp_path / "x.exr")]) == 2
    assert list(tmp_path.iterdir()) == []
