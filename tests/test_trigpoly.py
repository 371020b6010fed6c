"""raymarch.model.trigpoly: parsing, normal form, derivatives, bounds, periods, storage and GLSL.

The references (tests/reference_nodal.py) are written independently of the parser: the built-in
surfaces by hand in numpy, random formulas as expression trees with their own evaluators.
"""

from __future__ import annotations

import json
import math
import os
import random
import re
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from raymarch.gl import nodal as glsl_nodal  # noqa: E402
from raymarch.model import formula, nodal, trigpoly  # noqa: E402

import reference_nodal as ref  # noqa: E402

#: The trigonometric-polynomial engine's public names, from its four modules.
tp = SimpleNamespace(**{**vars(trigpoly), **vars(formula), **vars(nodal), **vars(glsl_nodal)})

IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
RNG = np.random.default_rng(20240611)
TAU = 2 * math.pi


def points(n=1000, scale=10.0, seed=0):
    return np.random.default_rng(seed).uniform(-scale, scale, size=(n, 3))


def unit_directions(n, seed=1):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def random_formulas(count=50, seed=7):
    rng = random.Random(seed)
    return [ref.random_formula(rng) for _ in range(count)]


SAMPLE_POLYS = [tp.BUILTINS[name].poly() for name in ("gyroid", "neovius", "lidinoid", "split-p")] + [
    tp.parse("cos(x/2 + y - pi/3) + 0.3 sin(3x/2 - z) cos 2y + (cos x + sin(y - z))^3")
]


# ----------------------------------------------------------------------------------------------
# Values


@pytest.mark.parametrize("name", sorted(ref.BUILTINS))
def test_builtin_matches_reference(name):
    surface = tp.BUILTINS[name]
    assert surface.name == name
    p = points()
    np.testing.assert_allclose(surface.poly().value(p), ref.evaluate(ref.BUILTINS[name], p), rtol=0, atol=1e-12)
    assert surface.poly() == tp.parse(surface.formula)
    assert surface.reference and surface.meaning


def test_builtins_are_complete():
    assert set(ref.BUILTINS) <= set(tp.BUILTINS)
    assert "Schoen 1970" in tp.BUILTINS["gyroid"].reference
    assert "NASA TN D-5541" in tp.BUILTINS["gyroid"].reference


@pytest.mark.parametrize("name", sorted(ref.BUILTINS))
def test_builtin_level_range_is_attained(name):
    surface = tp.BUILTINS[name]
    lo, hi = surface.level_range
    assert lo < surface.standard_level < hi
    g = np.linspace(0.0, TAU, 64, endpoint=False)
    grid = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    v = ref.evaluate(ref.BUILTINS[name], grid)
    # every level in the range is crossed: values on both sides of both ends
    assert v.min() < lo and v.max() > hi
    assert tp.BUILTINS[name].poly().period() == (TAU, TAU, TAU)


def test_random_formulas_match_their_trees():
    p = points(400, scale=7.0, seed=3)
    for text, fn in random_formulas():
        poly = tp.parse(text)
        expected = ref.evaluate(fn, p)
        scale = max(1.0, float(np.max(np.abs(expected))))
        np.testing.assert_allclose(poly.value(p), expected, rtol=0, atol=1e-11 * scale, err_msg=text)


def test_random_formulas_use_the_whole_syntax():
    texts = " ".join(text for text, _ in random_formulas())
    for piece in ("^", "/", "pi", "cos ", "sin ", "e-1", "sin(pi/6)", ") (", "-("):
        assert piece in texts, piece
    assert any(c.isdigit() and n in "cx(" for c, n in zip(texts, texts[1:]))  # implicit products


def test_power_of_a_sum_and_the_term_limit():
    poly = tp.parse("(cos x + cos y + cos z)^4")
    p = points(300)
    np.testing.assert_allclose(
        poly.value(p), ref.evaluate(lambda x, y, z: (np.cos(x) + np.cos(y) + np.cos(z)) ** 4, p), atol=1e-11
    )
    with pytest.raises(tp.FormulaError) as info:
        tp.parse("(cos x + cos y + cos z)^12")
    assert str(tp.MAX_TERMS) in str(info.value) and info.value.position == 23


@pytest.mark.parametrize(
    "a, b",
    [
        ("cos 2x", "cos(2x)"),
        ("cos 2x", "cos(2*x)"),
        ("sin x cos y", "sin(x)*cos(y)"),
        ("2pi cos x", "2*pi*cos(x)"),
        ("3cos(x)", "3 * cos(x)"),
        ("cos(2(x + y))", "cos(2x + 2y)"),
        ("cos(x + 2pi)", "cos x"),
        ("-cos(x)^2", "-(cos(x)^2)"),
        ("cos(x)/2", "0.5cos x"),
        ("cos(x)/(1 + 1)", "cos(x)/2"),
        ("1/2cos(x)", "0.5*cos(x)"),
        ("+cos(x)", "cos(x)"),
        ("sin(pi/2) cos x", "cos x"),
        ("cos(x)^0 + cos y", "1 + cos y"),
        ("cos(0.1x + 0.2x)", "cos(3x/10)"),
        ("  cos\tx  ", "cos(x)"),
        ("cos x cos y cos z", "cos(x)*cos(y)*cos(z)"),
        ("cos pi + cos x", "cos x - 1"),
    ],
)
def test_equivalent_spellings(a, b):
    pa, pb = tp.parse(a), tp.parse(b)
    p = points(50)
    np.testing.assert_allclose(pa.value(p), pb.value(p), atol=1e-12)
    assert_same_poly(pa, pb)


def assert_same_poly(a, b, tol=1e-12):
    assert [t.frequency for t in a.terms] == [t.frequency for t in b.terms]
    for s, t in zip(a.terms, b.terms):
        assert abs(s.amplitude - t.amplitude) <= tol
        assert abs(math.remainder(s.phase - t.phase, TAU)) <= tol
    assert abs(a.constant - b.constant) <= tol


# ----------------------------------------------------------------------------------------------
# Derivatives and bounds


def directional(poly, p, d, n):
    """dⁿ/dtⁿ f(p + t d) at t = 0 from the normal form: Σ a (ω·d)ⁿ cos(ω·p + φ + nπ/2)."""
    w = np.array([[float(c) for c in t.frequency] for t in poly.terms])
    a = np.array([t.amplitude for t in poly.terms])
    phi = np.array([t.phase for t in poly.terms])
    theta = p @ w.T + phi
    s = d @ w.T
    return np.sum(a * s**n * np.cos(theta + n * math.pi / 2), axis=-1)


@pytest.mark.parametrize("k", range(len(SAMPLE_POLYS)))
def test_gradient_and_hessian_match_finite_differences(k):
    poly = SAMPLE_POLYS[k]
    p = points(40, scale=5.0, seed=k)
    h = 1e-5
    eye = np.eye(3)
    fd_grad = np.stack([(poly.value(p + h * e) - poly.value(p - h * e)) / (2 * h) for e in eye], -1)
    scale = poly.lipschitz()
    np.testing.assert_allclose(poly.gradient(p), fd_grad, atol=1e-8 * scale)
    fd_hess = np.stack([(poly.gradient(p + h * e) - poly.gradient(p - h * e)) / (2 * h) for e in eye], -1)
    np.testing.assert_allclose(poly.hessian(p), fd_hess, atol=1e-7 * scale)
    np.testing.assert_allclose(poly.hessian(p), np.swapaxes(poly.hessian(p), -1, -2), atol=1e-12 * scale)


@pytest.mark.parametrize("k", range(len(SAMPLE_POLYS)))
def test_third_directional_matches_finite_differences(k):
    poly = SAMPLE_POLYS[k]
    p = points(40, scale=5.0, seed=10 + k)
    d = unit_directions(40, seed=k)
    h = 1e-5

    def second(q):
        return np.einsum("ni,nij,nj->n", d, poly.hessian(q), d)

    fd = (second(p + h * d) - second(p - h * d)) / (2 * h)
    bound = max(poly.derivative_bounds(v)[2] for v in d)
    np.testing.assert_allclose(poly.third_directional(p, d), fd, atol=1e-7 * bound)
    np.testing.assert_allclose(poly.third_directional(p, d), directional(poly, p, d, 3), atol=1e-12 * bound)


@pytest.mark.parametrize("k", range(len(SAMPLE_POLYS)))
def test_derivative_bounds_bound_the_derivatives(k):
    poly = SAMPLE_POLYS[k]
    p = points(2000, scale=20.0, seed=20 + k)
    ds = unit_directions(2000, seed=30 + k)
    # the first and second directional derivatives agree with the gradient and Hessian
    np.testing.assert_allclose(directional(poly, p, ds, 1), np.sum(poly.gradient(p) * ds, -1), atol=1e-11)
    np.testing.assert_allclose(directional(poly, p, ds, 2), np.einsum("ni,nij,nj->n", ds, poly.hessian(p), ds), atol=1e-10)
    for d in ds[:50]:
        bounds = poly.derivative_bounds(d)
        assert len(bounds) == 4 and all(isinstance(b, float) for b in bounds)
        for n, b in enumerate(bounds, 1):
            actual = np.abs(directional(poly, p, np.broadcast_to(d, p.shape), n))
            assert actual.max() <= b * (1 + 1e-12) + 1e-12, (n, actual.max(), b)
    # |∇f| <= Lipschitz everywhere
    assert np.linalg.norm(poly.gradient(p), axis=1).max() <= poly.lipschitz() * (1 + 1e-12)


def test_bounds_are_exact_for_schwarz():
    poly = tp.BUILTINS["schwarz"].poly()
    d = np.array([0.6, 0.0, 0.8])
    assert poly.derivative_bounds(d) == pytest.approx((1.4, 1.0, 0.6**3 + 0.8**3, 0.6**4 + 0.8**4))
    assert poly.lipschitz() == pytest.approx(3.0)


# ----------------------------------------------------------------------------------------------
# Periods


@pytest.mark.parametrize(
    "formula, period",
    [
        ("cos x + cos y + cos z", (TAU, TAU, TAU)),
        ("cos 2x + cos 2y + cos 2z", (math.pi, math.pi, math.pi)),
        ("cos(x/2 + y) + cos(3x/2 + z) + cos(y/3)", (2 * TAU, 3 * TAU, TAU)),
        ("cos(2x + 4y) + sin(6x) + cos(3z)", (math.pi, math.pi / 2, TAU / 3)),
        ("cos(2x/3) cos(4x/5) + cos y + cos z", (15 * math.pi, TAU, TAU)),
    ],
)
def test_period_is_the_least_one(formula, period):
    poly = tp.parse(formula)
    got = poly.period()
    assert got == pytest.approx(period, rel=1e-15)
    p = points(200, scale=3.0)
    for i, T in enumerate(got):
        e = np.eye(3)[i]
        np.testing.assert_allclose(poly.value(p + T * e), poly.value(p), atol=1e-11)
        for k in (2, 3, 5):  # no shorter period T/k along this axis
            assert np.max(np.abs(poly.value(p + (T / k) * e) - poly.value(p))) > 1e-3


def test_period_needs_all_three_axes():
    with pytest.raises(tp.FormulaError) as info:
        tp.parse("cos x + cos y").period()
    assert "x, y and z" in str(info.value) and "z" in str(info.value).split()[-1]


# ----------------------------------------------------------------------------------------------
# Normal form


def assert_normal(poly):
    freqs = [t.frequency for t in poly.terms]
    assert len(set(freqs)) == len(freqs)
    for t in poly.terms:
        assert t.amplitude >= 1e-12
        assert -math.pi < t.phase <= math.pi
        assert all(isinstance(c, Fraction) for c in t.frequency)
        first = next(c for c in t.frequency if c)
        assert first > 0
    assert list(poly.terms) == sorted(
        poly.terms, key=lambda t: (sum(abs(c) for c in t.frequency), tuple(-c for c in t.frequency))
    )


def test_normal_form():
    poly = tp.parse("cos(x) + cos(-x)")
    assert len(poly) == 1 and poly.constant == 0.0
    (t,) = poly.terms
    assert t.frequency == (1, 0, 0) and t.amplitude == pytest.approx(2.0) and t.phase == 0.0

    (t,) = tp.parse("-cos(x)").terms
    assert t.amplitude == 1.0 and t.phase == math.pi
    (t,) = tp.parse("cos(1 - x)").terms
    assert t.frequency == (1, 0, 0) and t.phase == pytest.approx(-1.0)
    (t,) = tp.parse("sin x").terms
    assert t.phase == pytest.approx(-math.pi / 2)
    (t,) = tp.parse("cos(x + 3pi)").terms
    assert t.phase == pytest.approx(math.pi)
    poly = tp.parse("cos(x) + 2 + sin(y - z) - sin(z - y) + cos(0x + 1)")
    assert poly.constant == pytest.approx(2 + math.cos(1)) and len(poly) == 2
    for text, _ in random_formulas(20):
        assert_normal(tp.parse(text))
    for s in tp.BUILTINS.values():
        assert_normal(s.poly())


def test_normal_form_from_raw_terms():
    raw = (
        tp.Term(-1.0, (-1, 0, 0), 0.5),
        tp.Term(2.0, (0, 0, 0), 0.0),
        tp.Term(1.0, (0, Fraction(1, 2), -1), 0.25),
        tp.Term(1.0, (0, Fraction(-1, 2), 1), -0.25),
        tp.Term(1e-13, (0, 0, 1), 0.0),
    )
    poly = tp.TrigPoly(raw, 1.0)
    assert poly.constant == 3.0
    assert [t.frequency for t in poly.terms] == [(1, 0, 0), (0, Fraction(1, 2), -1)]
    assert poly.terms[0].amplitude == 1.0 and poly.terms[0].phase == pytest.approx(math.pi - 0.5)
    assert poly.terms[1].amplitude == pytest.approx(2.0) and poly.terms[1].phase == pytest.approx(0.25)
    assert tp.TrigPoly(poly.terms, poly.constant) == poly  # idempotent
    assert_normal(poly)


def test_constant_formulas_are_refused():
    for text in ("sin(x)^2 + cos(x)^2", "2pi", "cos(x) - cos(x)", "cos(x - x)", "3"):
        with pytest.raises(tp.FormulaError) as info:
            tp.parse(text)
        assert "constant" in str(info.value) and info.value.position == 0


# ----------------------------------------------------------------------------------------------
# Storage and text


def test_dict_round_trip():
    for poly in SAMPLE_POLYS + [tp.parse("cos(x/3 + 2y/7) + cos y + cos z")]:
        data = json.loads(json.dumps(poly.to_dict()))
        assert tp.TrigPoly.from_dict(data) == poly
    data = tp.parse("cos(x/2) + cos y + cos z").to_dict()
    assert data["terms"][0]["frequency"] == ["1/2", 0, 0]


def _good():
    return tp.parse("cos(x/2) + cos y + cos z + 0.5").to_dict()


def _mutated(path, value):
    data = _good()
    target = data
    for key in path[:-1]:
        target = target[key]
    if value is KeyError:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return data


BAD_DICTS = [
    [],
    "cos x",
    None,
    {"terms": []},
    {**_good(), "extra": 1},
    _mutated(["constant"], "0.5"),
    _mutated(["constant"], float("nan")),
    _mutated(["constant"], True),
    _mutated(["terms"], {}),
    _mutated(["terms"], []),
    _mutated(["terms", 0], [1.0, [1, 0, 0], 0.0]),
    _mutated(["terms", 0, "amplitude"], "1"),
    _mutated(["terms", 0, "amplitude"], float("inf")),
    _mutated(["terms", 0, "amplitude"], 1e300),
    _mutated(["terms", 0, "phase"], None),
    _mutated(["terms", 0, "phase"], KeyError),
    _mutated(["terms", 0, "frequency"], [1, 0]),
    _mutated(["terms", 0, "frequency"], (1, 0, 0)),
    _mutated(["terms", 0, "frequency"], [1.5, 0, 0]),
    _mutated(["terms", 0, "frequency"], [True, 0, 0]),
    _mutated(["terms", 0, "frequency"], ["1/0", 0, 0]),
    _mutated(["terms", 0, "frequency"], ["abc", 0, 0]),
    _mutated(["terms", 0, "frequency"], ["1/1001", 0, 0]),
    _mutated(["terms", 0, "frequency"], [17, 0, 0]),
    _mutated(["terms", 0, "frequency"], ["9" * 40, 0, 0]),
    {"constant": 0.0, "terms": [{"amplitude": 1.0, "frequency": [0, 0, 0], "phase": 0.0}]},
    {"constant": 0.0, "terms": [{"amplitude": 1.0, "frequency": [k % 16 + 1, k // 16, 0], "phase": 0.0} for k in range(513)]},
]


@pytest.mark.parametrize("data", BAD_DICTS, ids=range(len(BAD_DICTS)))
def test_from_dict_rejects(data):
    with pytest.raises(tp.FormulaError) as info:
        tp.TrigPoly.from_dict(data)
    assert "\n" not in str(info.value)


def test_describe_reads_back():
    for poly in SAMPLE_POLYS + [s.poly() for s in tp.BUILTINS.values()]:
        text = poly.describe()
        assert "\n" not in text
        again = tp.parse(text)
        assert [t.frequency for t in again.terms] == [t.frequency for t in poly.terms]
        p = points(100)
        np.testing.assert_allclose(again.value(p), poly.value(p), atol=2e-5 * (1 + poly.lipschitz()))
    assert tp.parse("0.5cos(x + y - pi/2)").describe() == "0.5 sin(x + y)"
    assert tp.parse("0.5cos(x + y - 1)").describe() == "0.5 cos(x + y - 1)"
    assert tp.parse("cos(3x/2) - 2").describe() == "cos(3x/2) - 2"


# ----------------------------------------------------------------------------------------------
# Hostile input

HOSTILE = [
    ("tan(x)", "tan"),
    ("cos(cos(x))", "nested"),
    ("x^0.5", "exponent"),
    ("cos(x)/cos(y)", "constant"),
    ("cos(x)^-1", "exponent"),
    ("cos(x) +", "ends"),
    ("cos(x)*", "ends"),
    (")", "')'"),
    ("cos(x))", "')'"),
    ("(cos(x)", "never closed"),
    ("(" * 1000 + "cos x" + ")" * 1000, str(tp.MAX_DEPTH)),
    ("-" * 1000 + "cos x", str(tp.MAX_DEPTH)),
    ("1e999", "finite"),
    ("cos(x) * 1e308 * 1e308", "overflow"),
    ("cos(sqrt(2)*x)", "sqrt"),
    ("cos(1.23456789123*x)", "rational"),
    ("cos(pi x)", "rational"),
    ("__import__('os')", "not allowed"),
    ("x", "inside sin or cos"),
    ("cos(x) + y", "inside sin or cos"),
    ("z cos(x)", "inside sin or cos"),
    ("cos(x*y)", "linear"),
    ("cos(x^2)", "linear"),
    ("cos(x)^200", str(tp.MAX_POWER)),
    ("cos(x)^13", str(tp.MAX_POWER)),
    ("cos(x)^2^2", "parentheses"),
    ("cos x^2", "ambiguous"),
    ("cos(x)**2", "^"),
    ("cos(17x)", str(tp.MAX_FREQUENCY)),
    ("cos(16x) cos(x)", str(tp.MAX_FREQUENCY)),
    ("cos(x/997) cos(x/991) + cos y + cos z", str(tp.MAX_DENOMINATOR)),
    ("cos(x)/0", "zero"),
    ("cos(x)＋cos(y)", "character"),
    ("cos(x) + cos(y)\u200b", "character"),
    ("cos(x²)", "character"),
    ("cos(x) + cos(١y)", "character"),
    ("∞", "character"),
    ("cos x\n+ cos y", "character"),
    ("", "empty"),
    ("   ", "empty"),
    ("cos x + " * 625, str(tp.MAX_FORMULA_LENGTH)),  # 5000 characters
    ("cos", "after 'cos'"),
    ("cos -x", "after 'cos'"),
    ("cosx + cos y", "cos x"),
    ("2 3 cos(x)", "operator"),
    ("cos(x) 2", "operator"),
    ("cos(x) cos(y) 1.5.3", "operator"),
    ("sin()", "expected"),
    ("cos(x,y)", "character"),
    ("cos[x]", "character"),
    ("exp(x)", "exp"),
    ("1_000 cos x", "not allowed"),
    ("e^x", "not allowed"),
    ("lambda: cos(x)", "not allowed"),
    ("cos(x);import os", "character"),
    ("cos(x) + sin(y) + cos(z) +", "ends"),
    (
        "((cos x + cos y + cos z + cos(x+y) + cos(y+z))^3)^2 * ((cos x + cos y + cos z + cos(x+y) + cos(y+z))^3)^2",
        str(tp.MAX_TERMS),
    ),
]


@pytest.mark.parametrize("text, hint", HOSTILE, ids=[f"{i}:{t[:24]!r}" for i, (t, _) in enumerate(HOSTILE)])
def test_hostile_formulas_are_refused(text, hint):
    with pytest.raises(tp.FormulaError) as info:
        tp.parse(text)
    error = info.value
    message = str(error)
    assert isinstance(error, ValueError)
    assert isinstance(error.position, int) and 0 <= error.position <= len(text)
    assert message == f"column {error.position}: {error.reason}"
    assert "\n" not in message and "\r" not in message and len(message) < 300
    assert hint in message, message


def test_error_positions_point_at_the_problem():
    cases = {
        "cos x + tan(y)": 8,
        "cos(x) + cos(y) + x": 18,
        "cos(x)^0.5": 7,
        "cos(x) + (cos(y)": 16,
        "cos(x)/cos(y)": 6,
        "cos(y) + ?": 9,
        "cos(2.7182818x)": 3,
    }
    for text, position in cases.items():
        with pytest.raises(tp.FormulaError) as info:
            tp.parse(text)
        assert info.value.position == position, (text, str(info.value))


def test_non_string_formula():
    with pytest.raises(tp.FormulaError):
        tp.parse(None)
    with pytest.raises(tp.FormulaError):
        tp.parse(b"cos x")


def test_no_eval():
    source = (ROOT / "raymarch" / "model" / "trigpoly.py").read_text()
    assert not re.search(r"(?<![\w.])(eval|exec|compile)\s*\(|import ast|__import__|importlib", source)


# ----------------------------------------------------------------------------------------------
# GLSL

VALIDATOR = shutil.which("glslangValidator") or (
    "/usr/bin/glslangValidator" if os.path.exists("/usr/bin/glslangValidator") else None
)


def _hundred_terms():
    rng = random.Random(5)
    freqs = set()
    while len(freqs) < 100:
        w = (rng.randint(1, 4), rng.randint(-4, 4), rng.randint(-4, 4))
        freqs.add(w)
    terms = tuple(tp.Term(rng.uniform(0.1, 1.0), w, rng.uniform(-3, 3)) for w in sorted(freqs))
    poly = tp.parse(tp.TrigPoly(terms, 0.25).describe())
    assert len(poly) == 100
    return poly


def _shader(header: str, polys: dict) -> str:
    parts = [header, "out vec4 color;"]
    calls = []
    for prefix, poly in polys.items():
        parts.append(tp.glsl_functions(poly, prefix))
        calls.append(
            f"    acc += {prefix}_field(p) + dot({prefix}_gradient(p), d) + {prefix}_hessian(p)[1][2]"
            f" + {prefix}_third(p, d) + {prefix}_bounds(d).w + {prefix}_lipschitz();"
        )
    parts.append(
        "void main() {\n    vec3 p = vec3(gl_FragCoord.xy * 0.01, 0.5);\n"
        "    vec3 d = normalize(vec3(1.0, 2.0, 3.0));\n    float acc = 0.0;\n"
        + "\n".join(calls)
        + "\n    color = vec4(acc);\n}\n"
    )
    return "\n".join(parts)


def test_glsl_literals():
    assert tp.glsl_float(1.0) == "1.0"
    assert tp.glsl_float(1e-5) == "1.0e-05"
    assert tp.glsl_float(-0.0) == "0.0"
    assert tp.glsl_float(1.5e22) == "1.5e+22"
    assert float(tp.glsl_float(0.1)) == 0.1
    with pytest.raises(ValueError):
        tp.glsl_float(math.inf)
    for bad in ("1abc", "a__b", "gl_x", "", "a-b"):
        with pytest.raises(ValueError):
            tp.glsl_functions(SAMPLE_POLYS[0], bad)


def test_glsl_straight_and_looped():
    small = tp.glsl_functions(tp.BUILTINS["gyroid"].poly(), "gy")
    assert "for (" not in small and "gy_field" in small
    big = tp.glsl_functions(_hundred_terms(), "big")
    assert "for (int k = 0; k < big_N; ++k)" in big and "const vec3 big_W[100] = vec3[100](" in big


def test_glsl_compiles(tmp_path):
    if VALIDATOR is None:
        if IN_CI:
            pytest.fail("glslangValidator is missing, and CI must check the generated GLSL")
        pytest.skip("glslangValidator is not installed")
    polys = {name.replace("-", "_"): s.poly() for name, s in tp.BUILTINS.items()}
    polys["random100"] = _hundred_terms()
    polys["user"] = SAMPLE_POLYS[-1]
    for label, header in (("core", "#version 330 core"), ("es", "#version 300 es\nprecision highp float;")):
        path = tmp_path / f"trigpoly_{label}.frag"
        path.write_text(_shader(header, polys))
        result = subprocess.run([VALIDATOR, "-S", "frag", str(path)], capture_output=True, text=True, timeout=60)
        assert result.returncode == 0, result.stdout + result.stderr


def _gl_context():
    try:
        import moderngl
    except ImportError as error:  # pragma: no cover - moderngl is a dependency
        return None, None, f"moderngl is missing: {error}"
    from raymarch.gl.context import ContextError, create_context

    try:
        ctx = create_context()
    except ContextError as error:
        return None, None, f"no headless GL context: {error}"
    return moderngl, ctx, ""


def test_glsl_matches_numpy():
    """Run the generated functions (straight-line and looped) by transform feedback and compare
    every output with the float64 evaluation, to float32 accuracy."""
    moderngl, ctx, why = _gl_context()
    if ctx is None:
        if IN_CI:
            pytest.fail(why)
        pytest.skip(why)
    # Current only inside this block: a context left current breaks a later GLFW window's.
    ctx.__enter__()
    try:
        fbo = ctx.simple_framebuffer((1, 1))  # some drivers refuse to draw with no framebuffer
        fbo.use()
        rng = np.random.default_rng(11)
        n = 128
        p = rng.uniform(-3.0, 3.0, (n, 3)).astype("f4")
        d = unit_directions(n, seed=12).astype("f4")
        outputs = ["o_f", "o_g", "o_h0", "o_h1", "o_h2", "o_t", "o_b", "o_l"]
        for poly in (tp.BUILTINS["split-p"].poly(), SAMPLE_POLYS[-1], _hundred_terms()):
            source = (
                "#version 330 core\nin vec3 p;\nin vec3 d;\n"
                "out float o_f; out vec3 o_g; out vec3 o_h0; out vec3 o_h1; out vec3 o_h2;\n"
                "out float o_t; out vec4 o_b; out float o_l;\n"
                + tp.glsl_functions(poly, "u")
                + "void main() {\n    o_f = u_field(p); o_g = u_gradient(p); mat3 h = u_hessian(p);\n"
                "    o_h0 = h[0]; o_h1 = h[1]; o_h2 = h[2]; o_t = u_third(p, d); o_b = u_bounds(d);\n"
                "    o_l = u_lipschitz();\n}\n"
            )
            program = ctx.program(vertex_shader=source, varyings=outputs)
            vbo = ctx.buffer(np.hstack([p, d]).astype("f4").tobytes())
            vao = ctx.vertex_array(program, [(vbo, "3f 3f", "p", "d")])
            out = ctx.buffer(reserve=n * 19 * 4)
            vao.transform(out, moderngl.POINTS, vertices=n)
            got = np.frombuffer(out.read(), "f4").reshape(n, 19).astype(np.float64)
            p64, d64 = p.astype(np.float64), d.astype(np.float64)
            hess = poly.hessian(p64)
            want = np.hstack(
                [
                    poly.value(p64)[:, None],
                    poly.gradient(p64),
                    hess[:, :, 0],
                    hess[:, :, 1],
                    hess[:, :, 2],
                    poly.third_directional(p64, d64)[:, None],
                    np.array([poly.derivative_bounds(v) for v in d64]),
                    np.full((n, 1), poly.lipschitz()),
                ]
            )
            # float32 arguments of about |ω||p| <= 100 lose ~1e-5 of phase; scale by each output's size
            scale = 1.0 + np.abs(want).max(axis=0)
            assert np.max(np.abs(got - want) / scale) < 1e-4
            for resource in (out, vao, vbo, program):
                resource.release()
        fbo.release()
    finally:
        ctx.__exit__(None, None, None)
        ctx.release()
