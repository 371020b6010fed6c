"""Independent float64 references for raymarch.model.trigpoly: the built-in nodal surfaces written
out by hand in numpy, and random formulas generated as expression trees, each with its own numpy
evaluator built from the tree (so nothing here goes through the parser under test).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

sin, cos = np.sin, np.cos


def _schwarz(x, y, z):
    return cos(x) + cos(y) + cos(z)


def _gyroid(x, y, z):
    return sin(x) * cos(y) + sin(y) * cos(z) + sin(z) * cos(x)


def _schwarz_d(x, y, z):
    return sin(x) * sin(y) * sin(z) + sin(x) * cos(y) * cos(z) + cos(x) * sin(y) * cos(z) + cos(x) * cos(y) * sin(z)


def _neovius(x, y, z):
    return 3.0 * (cos(x) + cos(y) + cos(z)) + 4.0 * cos(x) * cos(y) * cos(z)


def _iwp(x, y, z):
    return 2.0 * (cos(x) * cos(y) + cos(y) * cos(z) + cos(z) * cos(x)) - (cos(2 * x) + cos(2 * y) + cos(2 * z))


def _fischer_koch_s(x, y, z):
    return cos(2 * x) * sin(y) * cos(z) + cos(x) * cos(2 * y) * sin(z) + sin(x) * cos(y) * cos(2 * z)


def _lidinoid(x, y, z):
    return (
        0.5 * (sin(2 * x) * cos(y) * sin(z) + sin(2 * y) * cos(z) * sin(x) + sin(2 * z) * cos(x) * sin(y))
        - 0.5 * (cos(2 * x) * cos(2 * y) + cos(2 * y) * cos(2 * z) + cos(2 * z) * cos(2 * x))
        + 0.15
    )


def _split_p(x, y, z):
    return (
        1.1 * (sin(2 * x) * sin(z) * cos(y) + sin(2 * y) * sin(x) * cos(z) + sin(2 * z) * sin(y) * cos(x))
        - 0.2 * (cos(2 * x) * cos(2 * y) + cos(2 * y) * cos(2 * z) + cos(2 * z) * cos(2 * x))
        - 0.4 * (cos(2 * x) + cos(2 * y) + cos(2 * z))
    )


#: name -> f(x, y, z) on numpy arrays
BUILTINS = {
    "schwarz": _schwarz,
    "gyroid": _gyroid,
    "schwarz-d": _schwarz_d,
    "neovius": _neovius,
    "iwp": _iwp,
    "fischer-koch-s": _fischer_koch_s,
    "lidinoid": _lidinoid,
    "split-p": _split_p,
}


def evaluate(f, points):
    """f(x, y, z) at points of shape (..., 3)."""
    p = np.asarray(points, dtype=np.float64)
    return f(p[..., 0], p[..., 1], p[..., 2])


# ----------------------------------------------------------------------------------------------
# Random formulas
#
# Every generator returns a Node: the text, a numpy evaluator, and two bounds that keep the
# expansion inside the parser's limits (the largest frequency component and the number of terms).


class Node:
    def __init__(self, text: str, fn, freq: float = 0.0, terms: int = 1, constant: bool = False):
        self.text, self.fn, self.freq, self.terms, self.constant = text, fn, freq, terms, constant


_COEFFICIENTS = [Fraction(1), Fraction(2), Fraction(1, 2), Fraction(3, 2), Fraction(1, 3), Fraction(3)]
_PHASES = [
    ("pi/3", math.pi / 3),
    ("pi/4", math.pi / 4),
    ("2pi/5", 2 * math.pi / 5),
    ("0.25", 0.25),
    ("1.5e-1", 0.15),
    ("pi", math.pi),
    ("sin(pi/6)", 0.5),
]
_VARS = "xyz"


def _coefficient_text(c: Fraction, var: str, rng) -> str:
    if c.denominator == 1:
        n = c.numerator
        if n == 1:
            return var
        return rng.choice([f"{n}{var}", f"{n}*{var}", f"{n} {var}"])
    if c.numerator == 1:
        return rng.choice([f"{var}/{c.denominator}", f"{float(c)!r}{var}" if c.denominator == 2 else f"{var}/{c.denominator}"])
    return rng.choice([f"{c.numerator}{var}/{c.denominator}", f"({c.numerator}/{c.denominator}){var}"])


def _linear(rng):
    """(text, evaluator, largest |component|) of a linear argument with an optional phase."""
    while True:
        coefs = [rng.choice([Fraction(0)] * 3 + _COEFFICIENTS) * rng.choice([1, -1]) for _ in range(3)]
        if any(coefs):
            break
    pieces, parts = [], []
    order = list(range(3))
    rng.shuffle(order)
    for i in order:
        c = coefs[i]
        if not c:
            continue
        text = _coefficient_text(abs(c), _VARS[i], rng)
        sign = "-" if c < 0 else "+"
        pieces.append((sign, text))
        parts.append((i, float(c)))
    phase_value = 0.0
    if rng.random() < 0.5:
        text, phase_value = rng.choice(_PHASES)
        sign = rng.choice(["+", "-"])
        pieces.insert(rng.randrange(len(pieces) + 1), (sign, text))
        if sign == "-":
            phase_value = -phase_value
    text = ("-" if pieces[0][0] == "-" else "") + pieces[0][1]
    for sign, piece in pieces[1:]:
        text += f" {sign} {piece}"

    def fn(x, y, z, parts=tuple(parts), phase=phase_value):
        xyz = (x, y, z)
        out = phase
        for i, c in parts:
            out = out + c * xyz[i]
        return out

    return text, fn, float(max(abs(c) for c in coefs)), coefs, phase_value


def _trig(rng) -> Node:
    name = rng.choice(["sin", "cos"])
    np_fn = np.sin if name == "sin" else np.cos
    text, arg, freq, coefs, phase = _linear(rng)
    simple = [i for i in range(3) if coefs[i]]
    if len(simple) == 1 and phase == 0.0 and coefs[simple[0]] > 0 and coefs[simple[0]].denominator == 1 and rng.random() < 0.6:
        n = coefs[simple[0]].numerator
        bare = f"{name} {'' if n == 1 else n}{_VARS[simple[0]]}"
        return Node(bare, lambda x, y, z: np_fn(arg(x, y, z)), freq, 1)
    return Node(f"{name}({text})", lambda x, y, z: np_fn(arg(x, y, z)), freq, 1)


def _constant(rng) -> Node:
    choices = [
        ("3", 3.0),
        ("0.5", 0.5),
        ("2", 2.0),
        ("pi/3", math.pi / 3),
        ("2pi", 2 * math.pi),
        ("1.25e-1", 0.125),
        ("cos(pi/3)", 0.5),
        (".75", 0.75),
        ("sin 1", math.sin(1.0)),
    ]
    text, value = rng.choice(choices)
    return Node(text, lambda x, y, z, v=value: v + 0.0 * x, 0.0, 0, constant=True)


def _paren(node: Node) -> str:
    return f"({node.text})"


def _factor(rng, depth: int) -> Node:
    r = rng.random()
    if depth <= 0 or r < 0.45:
        node = _trig(rng)
        if rng.random() < 0.25:  # a power of a single sine or cosine
            n = rng.randint(0, 3)
            base = node if not node.text.startswith(("sin ", "cos ")) else Node(f"({node.text})", node.fn, node.freq, 1)
            return Node(f"{base.text}^{n}", lambda x, y, z, f=node.fn, n=n: f(x, y, z) ** n, node.freq * n, max(1, n + 1))
        return node
    if r < 0.6:
        inner = _sum(rng, depth - 1)
        n = rng.randint(2, 3)
        if inner.freq * n > 12 or (inner.terms + 1) ** n > 300:
            n = 1
        text = f"({inner.text})^{n}" if n > 1 else f"({inner.text})"
        return Node(text, lambda x, y, z, f=inner.fn, n=n: f(x, y, z) ** n, inner.freq * n, (inner.terms + 1) ** n)
    if r < 0.75:
        inner = _sum(rng, depth - 1)
        text, value = rng.choice([("2", 2.0), ("pi", math.pi), ("0.5", 0.5), ("(1 + 2)", 3.0), ("4e0", 4.0)])
        return Node(f"({inner.text})/{text}", lambda x, y, z, f=inner.fn, v=value: f(x, y, z) / v, inner.freq, inner.terms)
    if r < 0.85:
        inner = _factor(rng, depth - 1)
        return Node(f"-{inner.text}", lambda x, y, z, f=inner.fn: -f(x, y, z), inner.freq, inner.terms, inner.constant)
    inner = _sum(rng, depth - 1)
    return Node(_paren(inner), inner.fn, inner.freq, inner.terms)


def _product(rng, depth: int) -> Node:
    count = rng.choice([1, 1, 2, 2, 3])
    factors = [_factor(rng, depth) for _ in range(count)]
    if rng.random() < 0.4:
        factors.insert(0, _constant(rng))
    # keep the expansion well inside the parser's limits
    while len(factors) > 1 and (sum(f.freq for f in factors) > 12 or np.prod([2 * f.terms + 1 for f in factors]) > 400):
        factors.pop()
    text = factors[0].text
    for prev, f in zip(factors, factors[1:]):
        starts_name_or_paren = f.text[:1].isalpha() or f.text[:1] == "("
        # implicit multiplication only before a name or '(' and never after a bare "cos 2x"
        # (whose argument would swallow a following number); and a sign needs '*'
        if starts_name_or_paren and rng.random() < 0.5:
            text += rng.choice([" ", ""]) if prev.constant and not prev.text[-1:].isalpha() else " "
            text += f.text
        else:
            text += f" * {f.text}"

    def fn(x, y, z, fs=tuple(f.fn for f in factors)):
        out = fs[0](x, y, z)
        for g in fs[1:]:
            out = out * g(x, y, z)
        return out

    terms = 1
    for f in factors:
        terms *= 2 * f.terms + 1
    return Node(text, fn, sum(f.freq for f in factors), terms, all(f.constant for f in factors))


def _sum(rng, depth: int) -> Node:
    count = rng.choice([1, 2, 2, 3, 3, 4])
    nodes = [_product(rng, depth) for _ in range(count)]
    while len(nodes) > 1 and sum(n.terms for n in nodes) > 120:
        nodes.pop()
    signs = [rng.choice([1.0, -1.0]) for _ in nodes]
    text = ("-" if signs[0] < 0 else "") + nodes[0].text
    for s, n in zip(signs[1:], nodes[1:]):
        text += f" {'-' if s < 0 else '+'} {n.text}"

    def fn(x, y, z, parts=tuple(zip(signs, (n.fn for n in nodes)))):
        out = 0.0
        for s, g in parts:
            out = out + s * g(x, y, z)
        return out

    return Node(text, fn, max(n.freq for n in nodes), sum(n.terms for n in nodes), all(n.constant for n in nodes))


def random_formula(rng, depth: int = 2):
    """(text, f(x, y, z)) for a random trigonometric formula, built as a tree by ``rng``
    (a ``random.Random``). It always depends on x, y and z (a cos x + cos y + cos z tail is
    added) and stays inside the parser's limits."""
    node = _sum(rng, depth)
    tail = rng.choice(["cos x + cos y + cos z", "sin(x) + sin(y) + sin(z)", "cos(x - y) + cos(y + z) + sin 2z"])
    tail_fn = {
        "cos x + cos y + cos z": lambda x, y, z: np.cos(x) + np.cos(y) + np.cos(z),
        "sin(x) + sin(y) + sin(z)": lambda x, y, z: np.sin(x) + np.sin(y) + np.sin(z),
        "cos(x - y) + cos(y + z) + sin 2z": lambda x, y, z: np.cos(x - y) + np.cos(y + z) + np.sin(2 * z),
    }[tail]
    text = f"{node.text} + {tail}"
    return text, (lambda x, y, z, f=node.fn, g=tail_fn: f(x, y, z) + g(x, y, z))
