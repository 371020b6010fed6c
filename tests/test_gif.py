"""GIF frames are dithered onto palettes that follow the frames: no posterisation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageFilter, ImageSequence
from raymarch.cli.main import main as raymarch


def smooth(image: Image.Image) -> np.ndarray:
    """What the eye sees of a dithered picture: the picture through a small box filter."""
    return np.asarray(image.convert("RGB").filter(ImageFilter.BoxBlur(2)), dtype=np.float64)


def test_gif_frames_keep_the_gradients_of_the_png_frames(tmp_path: Path) -> None:
    frames = tmp_path / "frames"
    common = ["--size", "96x96", "--frames", "3", "--ssaa", "1", "--quiet"]
    assert raymarch(["animate", *common, "-o", str(frames)]) == 0
    assert raymarch(["animate", "--stitch", str(frames), "-o", str(tmp_path / "sweep.gif"), "--quiet"]) == 0
    pngs = sorted(frames.glob("frame_*.png"))
    gif = [frame.copy() for frame in ImageSequence.Iterator(Image.open(tmp_path / "sweep.gif"))]
    assert len(gif) == len(pngs) == 3
    for png, frame in zip(pngs, gif):
        truth = Image.open(png)
        exact = np.asarray(truth.convert("RGB"), dtype=np.float64)
        drawn = np.asarray(frame.convert("RGB"), dtype=np.float64)
        # Undithered 256-colour octrees leave a low-pass error of about 1.8/255 on such frames
        # (bands in the sky, contours on the surface); dithered ones about 0.4.
        assert np.abs(smooth(frame) - smooth(truth)).mean() < 0.9
        assert np.abs(drawn - exact).mean() < 4.0
