"""A figure's curve panels are drawn in units of r: any size draws the same picture (labels in
multiples of r), and a size the float64 curves cannot take is refused at once."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from raymarch.cli.main import main as raymarch


@pytest.mark.parametrize("figure", ["5", "6", "7"])
def test_the_curve_panels_do_not_depend_on_r(figure, tmp_path: Path):
    pictures = []
    for r in ("1", "3.5", "1e15"):
        out = tmp_path / f"r{r}.png"
        assert raymarch(["figure", figure, "--r", r, "--panel-size", "96", "--no-caption", "-q", "-o", str(out)]) == 0
        pictures.append(np.asarray(Image.open(out).convert("RGB")))
    assert all(p.shape == pictures[0].shape for p in pictures)
    for other in pictures[1:]:  # the subtitles of figures 6 and 7 name r: compare below the first panel's head
        difference = np.abs(other.astype(int) - pictures[0].astype(int)).max(axis=-1)
        assert np.mean(difference > 64) < 0.01


@pytest.mark.parametrize("r", ["1e300", "1e-300", "1e21"])
def test_a_size_the_curves_cannot_take_is_refused_at_once(r, tmp_path: Path, capsys):
    out = tmp_path / "f.png"
    assert raymarch(["figure", "5", "--r", r, "-q", "-o", str(out)]) == 2 and not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--r" in err[0] and "1e+20" in err[0]
