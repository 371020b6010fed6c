"""The true Schwarz P, D and gyroid (raymarch.model.minimal) against independent exact points.

The exact points come from tests/reference_minimal.py: adaptive quadrature on straight paths and
a placement worked out by hand from the nodal forms' symmetry sites (nothing from the fit script
or the package). Bounds: distances in period units (the cell scaled to edge 1).
"""

from __future__ import annotations

import functools
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from raymarch.model import minimal
from raymarch.model.minimal import (
    KNOWN_AREA,
    MINIMAL,
    PERIOD,
    blend,
    level_set_area,
    load,
    mean_curvature,
    plus_minus,
    sham_table,
    signed_distance,
)
from raymarch.model.trigpoly import MAX_FREQUENCY, MAX_TERMS, TrigPoly

import reference_minimal as ref
import reference_sham as rs

NAMES = ["minimal-p", "minimal-d", "minimal-g"]
DATA = Path(minimal.__file__).parent / "data"
FILES = {"minimal-p": "minimal_p.json", "minimal-d": "minimal_d.json", "minimal-g": "minimal_g.json"}
SHAMS = {"minimal-p": "schwarz", "minimal-d": "schwarz-d", "minimal-g": "gyroid"}

#: What the issue asks of the fitted surfaces (period units).
MEAN_BOUND, MAX_BOUND = 2e-5, 2e-4
#: What the shipped fits reach on the reference points (largest of P, D, G: about 4.5e-6 and 2.0e-6).
SHIPPED_MAX, SHIPPED_MEAN = 1e-5, 4e-6
#: Largest |H| of the fitted fields at the exact points, cell of edge 1 (reached: P 1.0e-3, D 1.4e-3,
#: G 3.9e-3); the nodal shams reach 1.28, 0.38 and 0.21.
CURVATURE_BOUND = 5e-3


@pytest.fixture(scope="module")
def exact() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return {name: ref.exact_points(name, 120, seed=11) for name in NAMES}


@pytest.fixture(scope="module")
def triangle() -> float:
    return ref.triangle_area()


# ----------------------------------------------------------------------------------------------
# The files


@pytest.mark.parametrize("name", NAMES)
def test_json_loads_and_validates(name):
    data = json.loads((DATA / FILES[name]).read_text(encoding="utf-8"))
    assert data["name"] == name and data["sham"] == SHAMS[name]
    assert data["source"] == "scripts/fit_minimal.py"
    assert math.degrees(ref.THETA[name]) == pytest.approx(data["theta_degrees"], abs=1e-7)
    poly = TrigPoly.from_dict(data["trigpoly"])
    assert 0 < len(poly) <= MAX_TERMS
    for t in poly.terms:
        assert all(c.denominator == 1 and abs(c) <= MAX_FREQUENCY for c in t.frequency)
    fit = data["fit"]
    assert fit["terms"] == len(poly) and fit["points"] >= 1000
    assert 0 < fit["mean_distance"] <= MEAN_BOUND and 0 < fit["max_distance"] <= MAX_BOUND
    assert data["area_per_cell"] == pytest.approx(KNOWN_AREA[name], abs=2e-6)
    s = load(data)
    assert s.poly == poly == MINIMAL[name].poly
    assert s.sham == SHAMS[name] and s.area_per_cell == MINIMAL[name].area_per_cell
    assert s.points.shape[1] == 3 and len(s.points) >= 300 and s.boundary.shape[1] == 3
    # the stored exact points lie on the stored field
    d, _ = signed_distance(poly, s.all_points())
    assert np.max(np.abs(d)) / PERIOD <= fit["max_distance"] * 1.5


def test_load_rejects_bad_data():
    good = json.loads((DATA / FILES["minimal-p"]).read_text(encoding="utf-8"))
    cases = []
    for key in ("trigpoly", "fit", "surface_points"):
        bad = dict(good)
        del bad[key]
        cases.append(bad)
    cases.append({**good, "sham": "gyroid"})
    cases.append({**good, "name": "minimal-x"})
    cases.append({**good, "extra": 1})
    cases.append({**good, "fit": {**good["fit"], "terms": 3}})
    cases.append({**good, "area_per_cell": -1.0})
    cases.append({**good, "surface_points": [[0.0, 1.0]]})
    term = {"amplitude": 1.0, "frequency": [17, 0, 0], "phase": 0.0}
    cases.append({**good, "trigpoly": {"constant": 0.0, "terms": [term]}})
    for bad in cases:
        with pytest.raises(ValueError):
            load(bad)
    with pytest.raises(ValueError):
        load("[1, 2]")


# ----------------------------------------------------------------------------------------------
# The reference itself


@pytest.mark.parametrize("name", NAMES)
def test_reference_placement_closes(name):
    pl = ref.placement(name)
    assert pl.mismatch < 1e-8  # the corner displacement points from the −4 site to the −3 site
    assert np.abs(pl.q.T @ pl.q - np.eye(3)).max() < 1e-12


@pytest.mark.parametrize("name", NAMES)
def test_reference_area_per_cell(name, triangle):
    area = ref.area_per_cell(name, triangle)
    assert area == pytest.approx(KNOWN_AREA[name], abs=1e-6)  # asked: 1e-3
    assert MINIMAL[name].area_per_cell == pytest.approx(area, abs=1e-6)


# ----------------------------------------------------------------------------------------------
# The shipped surfaces against the reference points


@pytest.mark.parametrize("name", NAMES)
def test_exact_points_lie_on_the_true_surface(name, exact):
    p, _ = exact[name]
    poly = MINIMAL[name].poly
    first = np.abs(poly.value(p)) / np.linalg.norm(poly.gradient(p), axis=1) / PERIOD
    newton = np.abs(signed_distance(poly, p)[0]) / PERIOD
    assert np.allclose(first, newton, rtol=1e-3, atol=1e-12)
    for d in (first, newton):
        assert d.mean() <= MEAN_BOUND and d.max() <= MAX_BOUND
        assert d.mean() <= SHIPPED_MEAN and d.max() <= SHIPPED_MAX


@pytest.mark.parametrize("name", NAMES)
def test_normals_follow_the_sham_and_the_gradient_is_about_one(name, exact):
    p, n = exact[name]
    s = MINIMAL[name]
    g = s.poly.gradient(p)
    assert np.all(np.sum(g * n, axis=1) > 0.97) and np.all(np.linalg.norm(g, axis=1) < 1.03)
    assert np.all(np.sum(s.sham_poly().gradient(p) * n, axis=1) > 0)
    # the unit normals agree with the field's to the fit's accuracy
    cos = np.sum(g * n, axis=1) / np.linalg.norm(g, axis=1)
    assert np.min(cos) > 1 - 1e-6


@pytest.mark.parametrize("name", NAMES)
def test_shams_are_measurably_farther(name, exact):
    p, _ = exact[name]
    s = MINIMAL[name]
    true = np.abs(signed_distance(s.poly, p)[0])
    sham = np.abs(signed_distance(s.sham_poly(), p)[0])
    assert sham.mean() >= 10 * true.mean()
    assert sham.mean() >= 100 * true.mean()  # the shipped fits: 100× (G) to 10⁴× (P)


@pytest.mark.parametrize("name", NAMES)
def test_mean_curvature_near_zero(name, exact):
    p, _ = exact[name]
    s = MINIMAL[name]
    h_true = np.abs(mean_curvature(s.poly, p)) * PERIOD
    assert h_true.max() <= CURVATURE_BOUND
    _, feet = signed_distance(s.sham_poly(), p)
    h_sham = np.abs(mean_curvature(s.sham_poly(), feet)) * PERIOD
    assert h_sham.max() >= 40 * h_true.max()


def test_grid_area_method_reproduces_the_exact_area():
    s = MINIMAL["minimal-p"]
    # a 64³ grid (the package uses 96³) is converged to 1e-6 here
    assert level_set_area(s.poly, s.gradient_scale, n=64) == pytest.approx(KNOWN_AREA["minimal-p"], abs=1e-4)
    # and measures the sham's area: the nodal P has more area than the true one
    assert level_set_area(s.sham_poly(), s.sham_gradient_scale, n=64) == pytest.approx(2.35257, abs=1e-4)


# ----------------------------------------------------------------------------------------------
# Blending


@pytest.mark.parametrize("name", NAMES)
def test_blend_ends_are_the_sham_and_the_true_surface(name, exact):
    s = MINIMAL[name]
    q = np.random.default_rng(5).uniform(0, PERIOD, (200, 3))
    b0, b1 = blend(name, 0), blend(name, 1.0)
    assert np.allclose(b0.value(q), s.sham_poly().value(q) / s.sham_gradient_scale, atol=1e-12)
    assert np.allclose(b1.value(q), s.poly.value(q) / s.gradient_scale, atol=1e-12)
    p, _ = exact[name]
    d0 = np.abs(signed_distance(b0, p)[0])
    d1 = np.abs(signed_distance(b1, p)[0])
    dh = np.abs(signed_distance(blend(name, 0.5), p)[0])
    assert np.allclose(d0, np.abs(signed_distance(s.sham_poly(), p)[0]), atol=1e-12)
    assert d1.max() / PERIOD <= SHIPPED_MAX
    assert d1.mean() < dh.mean() < d0.mean()
    assert len(blend(name, 0.5)) <= MAX_TERMS
    # both normalised fields have unit mean gradient on the exact points
    for b in (b0, b1):
        assert np.mean(np.linalg.norm(b.gradient(s.points), axis=1)) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("b", [-0.01, 1.01, math.nan, math.inf, True, "0.5", None])
def test_blend_rejects_values_outside_the_unit_interval(b):
    with pytest.raises(ValueError):
        blend("minimal-p", b)


def test_blend_rejects_unknown_names():
    with pytest.raises(ValueError):
        blend("schwarz", 0.5)


# ----------------------------------------------------------------------------------------------
# The sham table


@pytest.mark.parametrize("name", NAMES)
def test_sham_table(name, exact):
    s = MINIMAL[name]
    t = sham_table(name)
    p, _ = exact[name]
    d = np.abs(signed_distance(s.sham_poly(), p)[0]) / PERIOD
    assert d.max() <= t.max_distance_period * 1.001
    assert t.mean_distance_period == pytest.approx(d.mean(), rel=0.35)  # different samples
    assert t.max_distance == pytest.approx(t.max_distance_period * PERIOD)
    assert max(-t.signed_range[0], t.signed_range[1]) == pytest.approx(t.max_distance)
    # the farthest point is an exact point of the true surface, its foot a point of the sham
    at, foot = np.array(t.max_at), np.array(t.max_foot)
    assert abs(signed_distance(s.poly, at[None])[0][0]) / PERIOD <= SHIPPED_MAX
    assert abs(s.sham_poly().value(foot)) < 1e-9
    assert np.linalg.norm(at - foot) == pytest.approx(t.max_distance, rel=1e-6)
    assert t.true_fit_max_distance_period <= SHIPPED_MAX
    assert t.area_true == s.area_per_cell
    assert abs(t.area_sham - t.area_true) > 1e-4  # the sham's area differs measurably
    assert t.volume_fraction_true == pytest.approx(0.5, abs=1e-3)
    assert t.volume_fraction_sham == pytest.approx(0.5, abs=1e-3)
    assert t.max_mean_curvature_sham_period > 0.2 > 40 * t.max_mean_curvature_true_period
    assert math.isnan(t.area_true_grid)
    assert len(t.rows()) == 5


# ----------------------------------------------------------------------------------------------
# The sham table's error bars, against the independent quadrature of tests/reference_sham.py

#: The issue's requirement: every error bar below 0.5% of its value.
RELATIVE_ERROR = 0.005


@functools.lru_cache(maxsize=None)
def reference_distances(name: str) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(mean to the sham, mean to the true field, true area) at two orders of the reference."""
    return rs.distances(name, MINIMAL[name].poly, 24), rs.distances(name, MINIMAL[name].poly, 36)


def test_the_reference_points_are_the_quad_points():
    tau = ref.sample_taus("minimal-g", 8, seed=4)  # near the flat corner and far from it, both triangles
    for name in NAMES:
        assert np.abs(rs.weierstrass(tau, rs.THETA[name]) - ref.we_points(tau, rs.THETA[name])).max() < 1e-13
    assert math.degrees(rs.THETA["minimal-g"]) == pytest.approx(38.0147740, abs=1e-7)
    assert np.sum(rs.nodes(20, False).weights) == pytest.approx(ref.triangle_area(), abs=1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_sham_table_means_and_areas_agree_with_an_independent_quadrature(name):
    t = sham_table(name)
    coarse, fine = reference_distances(name)
    cases = [
        (t.mean_distance, t.mean_distance_error, 0),
        (t.true_fit_mean_distance_period * PERIOD, t.true_fit_mean_distance_period_error * PERIOD, 1),
        (t.area_true, t.area_true_error, 2),
    ]
    for value, error, k in cases:
        assert 0 < error <= RELATIVE_ERROR * value
        # within the stated error bar and the reference's own (the difference of its two orders)
        assert abs(value - fine[k]) <= error + abs(fine[k] - coarse[k]) + 1e-12 * value
    assert t.area_true == pytest.approx(KNOWN_AREA[name], abs=1e-6)
    assert 0 < t.area_sham_error <= RELATIVE_ERROR * t.area_sham
    a12, a18 = rs.sham_area(name, 12), rs.sham_area(name, 18)
    assert abs(t.area_sham - a18) <= t.area_sham_error + abs(a18 - a12) + 1e-9  # 1e-9: the reference's differences
    # the grid method (∫δ_ε(f)|∇f| dV, docs/minimal.md §4) agrees within its stated 2e-5
    s = MINIMAL[name]
    assert level_set_area(s.sham_poly(), s.sham_gradient_scale) == pytest.approx(t.area_sham, abs=2e-5)
    # the shipped 400 area-uniform points: a Monte Carlo estimate, within 3 standard errors
    d = np.abs(signed_distance(s.sham_poly(), s.points)[0])
    assert abs(d.mean() - t.mean_distance) <= 3 * d.std() / math.sqrt(len(d))


@pytest.mark.parametrize("name", NAMES)
def test_sham_table_maxima_agree_with_an_independent_search(name):
    t = sham_table(name)
    s = MINIMAL[name]
    sham, true = rs.sham_field(name), rs.poly_field(s.poly)
    cases = [
        (t.max_distance, t.max_distance_error, lambda p: np.abs(rs.nearest(sham, p)[0])),
        (t.true_fit_max_distance_period * PERIOD, t.true_fit_max_distance_period_error * PERIOD,
         lambda p: np.abs(rs.nearest(true, p)[0])),
        (t.max_mean_curvature_sham, t.max_mean_curvature_sham_error,
         lambda p: np.abs(rs.mean_curvature(sham, rs.nearest(sham, p)[1]))),
        (t.max_mean_curvature_true, t.max_mean_curvature_true_error, lambda p: np.abs(rs.mean_curvature(true, p))),
    ]
    for value, error, fun in cases:
        assert 0 < error <= RELATIVE_ERROR * value
        found = rs.maximum(name, fun)
        # the reference's search finds nothing higher (beyond the error bar) ...
        assert found <= value + error + 1e-12 * value
        # ... and comes as close as its optimiser converges (a lower bound: values at exact points)
        assert found >= value * (1 - 1e-8)
    # the farthest point is as far as stated, by the reference's own nearest-point solve
    assert abs(rs.nearest(sham, np.array([t.max_at]))[0][0]) == pytest.approx(t.max_distance, rel=1e-12)
    assert t.max_at_error < 1e-4
    assert t.volume_fraction_error == 0 and t.volume_fraction_sham == t.volume_fraction_true == 0.5


_NUMBER = r"-?\d+(?:\.\d+)?(?:e[-+]\d+)?"
_PM = rf"{_NUMBER} ± {_NUMBER}"


@pytest.mark.parametrize(
    "value, error, text",
    [
        (4.30810654e-3, 2.7e-12, "4.3081065e-03 ± 5e-11"),
        (4.99218e-7, 4.2e-10, "4.992e-07 ± 5e-10"),
        (2.3451029, 3e-7, "2.3451029 ± 3e-07"),
        (0.5, 0.0, "0.5 ± 0"),
        (1.2825498, 0.04, "1.28 ± 0.04"),
        (3.0, 0.96, "3 ± 1"),
    ],
)
def test_plus_minus(value, error, text):
    assert plus_minus(value, error) == text


def test_plus_minus_covers_the_value_and_its_error():
    rng = np.random.default_rng(2)
    for _ in range(300):
        value = float(rng.uniform(-1, 1) * 10.0 ** rng.uniform(-8, 3))
        error = abs(value) * 10.0 ** rng.uniform(-14, -0.5)
        shown, err = (float(x) for x in plus_minus(value, error).split(" ± "))
        assert err >= error and abs(shown - value) <= err


def test_raymarch_sham_prints_an_error_bar_on_every_number(capsys):
    from raymarch.cli.main import main

    assert main(["sham", "p"]) == 0
    out = capsys.readouterr().out
    t = sham_table("minimal-p")
    lines = out.splitlines()
    for quantity, _, _ in t.rows():
        (line,) = [x for x in lines if x.strip().startswith(quantity)]
        assert re.fullmatch(rf"\s*{_PM}\s+{_PM}\s*", line.strip()[len(quantity):]), line
    (line,) = [x for x in lines if "the largest distance" in x]
    assert re.fullmatch(
        rf"  the largest distance, {_PM} \(absolute, 2 pi cell\), is at the exact point "
        rf"\({_NUMBER}, {_NUMBER}, {_NUMBER}\) ± {_NUMBER}",
        line,
    ), line
    # the footer says how each number and its error were found, in sentences that read as meant
    assert "sham area by true" not in out
    assert "areas: the true surface's is exact" in out
    assert "± is the difference from 32² nodes" in out
