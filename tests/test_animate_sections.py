"""``raymarch animate --section PLANE --param section --from A --to B``: the cut view of every
frame, the plane moved along its normal, frames equal to SectionRenderer.cut and resumable."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from raymarch import Scene, cli
from raymarch.gl.sections import SectionRenderer
from raymarch.io.metadata import read_png_metadata
from raymarch.model.planes import Plane, matching_curve
from raymarch.model.tracing import Tracing

SIZE = (40, 30)
SWEEP = ["animate", "--surface", "schwarz", "--frames", "3", "--size", f"{SIZE[0]}x{SIZE[1]}", "-q"]


@pytest.fixture(scope="module")
def sections(renderer):
    with SectionRenderer(renderer.ctx) as pass_:
        yield pass_


def frame(folder, k):
    with Image.open(folder / f"frame_{k:05d}.png") as image:
        return np.asarray(image.convert("RGB"))


@pytest.mark.parametrize("plane,offsets", [("z=0", (-1.0, 0.0, 1.0)), ("1,1,1@0", (-0.5, 0.25, 1.0))])
def test_section_sweep_frames_are_the_cut_view(tmp_path, sections, plane, offsets):
    out = tmp_path / "cut"
    start, stop = offsets[0], offsets[-1]
    assert cli.main([*SWEEP, "--section", plane, "--param", "section", "--from", str(start), "--to", str(stop),
                     "--ssaa", "2", "-o", str(out)]) == 0
    normal = Plane.parse(plane).normal
    for k in range(3):
        offset = start + (stop - start) * k / 2
        cut = Plane.parse(plane).moved(offset)
        scene, camera, settings = read_png_metadata(out / f"frame_{k:05d}.png")  # the default view, framed
        assert scene == Scene() and camera == read_png_metadata(out / "frame_00000.png")[1]  # one framing for the sweep
        expected = sections.cut(scene, camera, cut, SIZE, matching_curve(scene, cut), ssaa=2, tracing=Tracing())
        assert np.array_equal(frame(out, k), expected), k
        stored = Plane.parse(settings["section"])
        assert stored.normal == pytest.approx(normal) and stored.offset == pytest.approx(offset)


def test_section_frames_resume_and_refuse_other_animations(tmp_path, capsys):
    out = tmp_path / "cut"
    args = [*SWEEP, "--section", "z=0", "--param", "section", "--from", "-1", "--to", "1", "-o", str(out)]
    assert cli.main(args) == 0
    assert cli.main(args[:-1] + [str(out)]) == 0  # a rerun: every frame is there
    capsys.readouterr()
    assert cli.main([*SWEEP, "--param", "c", "--from", "-1", "--to", "1", "-o", str(out)]) == 2
    assert "belongs to another animation" in capsys.readouterr().err
    assert cli.main([*SWEEP, "--param", "section", "--from", "-1", "--to", "1", "-o", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--section PLANE" in err
    assert cli.main([*SWEEP, "--section", "w=1", "--param", "c", "--from", "0", "--to", "1", "-o", str(tmp_path / "x")]) == 2
    assert "--section" in capsys.readouterr().err and not (tmp_path / "x").exists()
