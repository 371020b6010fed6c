"""Trigonometric polynomials: every nodal triply periodic surface, and formulas of the user's own.

A *trigonometric polynomial* is a field

    f(p) = a0 + Σ_k a_k cos(ω_k·p + φ_k),        p = (x, y, z),

with real amplitudes a_k, rational frequency vectors ω_k and real phases φ_k. Sums, products
and whole powers of sines and cosines of linear forms are all of this kind, by the
product-to-sum identity cos A cos B = ½[cos(A − B) + cos(A + B)] and sin u = cos(u − π/2).

**Normal form.** A :class:`TrigPoly` always holds its terms in one canonical form, so that two
formulas of the same field compare equal:

- no two terms share a frequency (a cos(θ + φ1) + b cos(θ + φ2) = R cos(θ + ψ): the phasors
  a·e^{iφ1} + b·e^{iφ2} = R·e^{iψ} add);
- the first nonzero component of every frequency is positive (cos(−u) = cos(u) flips the
  sign of the frequency and of the phase);
- zero frequencies are folded into the constant a0;
- amplitudes are positive (a negative amplitude adds π to the phase) and phases lie in (−π, π];
- terms with amplitude below 1e-12 are dropped;
- terms are sorted by the 1-norm of the frequency, then by the frequency, descending
  component by component (so cos x, cos y, cos z come in that order).

**Bounds.** Along a ray p + t·d the n-th derivative of one term is
a_k (ω_k·d)^n cos(ω_k·p + φ_k + t ω_k·d + nπ/2), so for every point and every t

    |dⁿ/dtⁿ f(p + t d)| ≤ Σ_k |a_k| |ω_k·d|ⁿ,

and |∇f| ≤ Σ_k |a_k| |ω_k|. These are the constants the sphere tracer's step rules need
(docs/math.md §5, "Safe steps"): :meth:`TrigPoly.derivative_bounds` gives them for n = 1..4 and
:meth:`TrigPoly.lipschitz` the global gradient bound; :func:`glsl_functions` emits the same in
GLSL, together with the exact field, gradient, Hessian and third directional derivative.

**Formulas.** :func:`parse` reads a formula with a hand-written recursive-descent parser (no
``eval``, ``ast`` or ``compile``). It understands numbers (``2``, ``0.5``, ``1e-3``), ``pi``,
``x``, ``y``, ``z``, ``+ - * /``, ``^`` with a whole-number exponent, ``sin`` and ``cos`` with or
without parentheses (``cos 2x`` is cos(2x), ``sin x cos y`` is sin(x)·cos(y)), parentheses and
implicit multiplication (``2pi``, ``3cos(x)``, ``2(x + y)``). Every refusal is a
:class:`FormulaError` with the 0-based column of the problem and a one-line message. The limits
are the module constants :data:`MAX_FORMULA_LENGTH`, :data:`MAX_TERMS`, :data:`MAX_POWER`,
:data:`MAX_DEPTH`, :data:`MAX_FREQUENCY`, :data:`MAX_DENOMINATOR`, :data:`MAX_COEFFICIENT` and
:data:`MAX_EXPANSION_WORK`.

:data:`BUILTINS` names the classical nodal surfaces (Schwarz P and D, the gyroid, Neovius,
I-WP, Fischer–Koch S, the lidinoid and split P) with the range of levels whose level set is
not empty.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

__all__ = [
    "BUILTINS",
    "MAX_COEFFICIENT",
    "MAX_DENOMINATOR",
    "MAX_DEPTH",
    "MAX_EXPANSION_WORK",
    "MAX_FORMULA_LENGTH",
    "MAX_FREQUENCY",
    "MAX_POWER",
    "MAX_TERMS",
    "STRAIGHT_LINE_TERMS",
    "FormulaError",
    "NodalSurface",
    "Term",
    "TrigPoly",
    "glsl_functions",
    "glsl_float",
    "parse",
]

#: Longest formula :func:`parse` reads, in characters.
MAX_FORMULA_LENGTH = 4000
#: Most terms a field may have, in its normal form and at every step of the expansion.
MAX_TERMS = 512
#: Largest exponent after ``^``.
MAX_POWER = 12
#: Deepest nesting of parentheses, function calls and unary signs.
MAX_DEPTH = 64
#: Largest absolute value of a frequency component.
MAX_FREQUENCY = 16
#: Largest denominator of a frequency component; a coefficient of x, y or z must be within
#: 1e-9 of a fraction with at most this denominator.
MAX_DENOMINATOR = 1000
#: Largest absolute value of an amplitude or of the constant.
MAX_COEFFICIENT = 1e9
#: Most term-by-term products one expansion may take (bounds the parser's work).
MAX_EXPANSION_WORK = 400_000
#: Up to this many terms :func:`glsl_functions` emits straight-line code; above, arrays and loops.
STRAIGHT_LINE_TERMS = 64

_TAU = 2.0 * math.pi
_RATIONAL_TOLERANCE = 1e-9
_DROP = 1e-12  # absolute: smaller amplitudes leave the normal form
_RESIDUE = 1e-13  # relative: roundoff left by cancellation during the expansion
_AXES = "xyz"


class FormulaError(ValueError):
    """A formula, or a stored field, that cannot be used.

    ``position`` is the 0-based column in the formula where the problem is (``None`` where it
    is not about one place in a formula text); ``reason`` is the message without the column.
    ``str(error)`` is one line: ``"column 7: 'tan' is not allowed (functions: sin, cos)"``.
    """

    def __init__(self, reason: str, position: int | None = None):
        reason = " ".join(str(reason).split())  # always one line
        self.reason = reason
        self.position = position
        super().__init__(reason if position is None else f"column {position}: {reason}")


# ----------------------------------------------------------------------------------------------
# The normal form


def _fraction(value) -> Fraction:
    if isinstance(value, bool) or not isinstance(value, (int, Fraction, str)):
        raise TypeError(f"a frequency component must be an int, a Fraction or a string, not {type(value).__name__}")
    return Fraction(value)


def _wrap(phase: float) -> float:
    """The angle in (−π, π] equal to ``phase`` modulo 2π."""
    phase = math.remainder(phase, _TAU)
    if phase <= -math.pi:
        phase = math.pi
    return phase + 0.0  # no −0.0


def _negative(w) -> bool:
    for c in w:
        if c:
            return c < 0
    return False


def _sort_key(term: "Term"):
    w = term.frequency
    return (sum(abs(c) for c in w), tuple(-c for c in w))


@dataclass(frozen=True)
class Term:
    """``amplitude · cos(frequency · p + phase)``; the frequency is three Fractions."""

    amplitude: float
    frequency: tuple[Fraction, Fraction, Fraction]
    phase: float

    def __post_init__(self):
        w = tuple(self.frequency)
        if len(w) != 3:
            raise ValueError("a frequency has three components")
        object.__setattr__(self, "frequency", tuple(_fraction(c) for c in w))
        object.__setattr__(self, "amplitude", float(self.amplitude))
        object.__setattr__(self, "phase", float(self.phase))
        if not (math.isfinite(self.amplitude) and math.isfinite(self.phase)):
            raise ValueError("amplitude and phase must be finite")


@dataclass(frozen=True)
class TrigPoly:
    """``constant + Σ term``, always in the normal form of the module docstring.

    Constructing one from any terms normalises them, so equal fields compare equal.
    """

    terms: tuple[Term, ...]
    constant: float = 0.0
    # the terms as arrays, for evaluation: frequencies (K, 3), amplitudes (K,), phases (K,)
    _w: np.ndarray = field(init=False, repr=False, compare=False)
    _a: np.ndarray = field(init=False, repr=False, compare=False)
    _phi: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        constant = float(self.constant)
        groups: dict[tuple, list[tuple[float, float]]] = {}
        for term in self.terms:
            if not isinstance(term, Term):
                raise TypeError(f"terms must be Term, not {type(term).__name__}")
            w, a, phi = term.frequency, term.amplitude, term.phase
            if not any(w):
                constant += a * math.cos(phi)
                continue
            if _negative(w):
                w, phi = tuple(-c for c in w), -phi
            groups.setdefault(w, []).append((a, phi))
        terms = []
        for w, parts in groups.items():
            if len(parts) == 1:
                a, phi = parts[0]
                if a < 0:
                    a, phi = -a, phi + math.pi
            else:
                c = sum(a * complex(math.cos(phi), math.sin(phi)) for a, phi in parts)
                a, phi = abs(c), math.atan2(c.imag, c.real)
            if a < _DROP:
                continue
            terms.append(Term(a, w, _wrap(phi)))
        terms.sort(key=_sort_key)
        if not math.isfinite(constant):
            raise ValueError("the constant must be finite")
        object.__setattr__(self, "terms", tuple(terms))
        object.__setattr__(self, "constant", constant + 0.0)
        k = len(terms)
        object.__setattr__(self, "_w", np.array([[float(c) for c in t.frequency] for t in terms], float).reshape(k, 3))
        object.__setattr__(self, "_a", np.array([t.amplitude for t in terms], float))
        object.__setattr__(self, "_phi", np.array([t.phase for t in terms], float))

    def __len__(self) -> int:
        return len(self.terms)

    # -- evaluation ------------------------------------------------------------------------

    def _theta(self, points) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64)
        if p.shape[-1:] != (3,):
            raise ValueError(f"points must have shape (..., 3), not {p.shape}")
        return p @ self._w.T + self._phi

    def _along(self, d) -> np.ndarray:
        d = np.asarray(d, dtype=np.float64)
        if d.shape[-1:] != (3,):
            raise ValueError(f"a direction must have shape (..., 3), not {d.shape}")
        return d @ self._w.T

    def value(self, points) -> np.ndarray:
        """f at ``points`` (shape (..., 3)), float64 of shape (...)."""
        return self.constant + np.cos(self._theta(points)) @ self._a

    def gradient(self, points) -> np.ndarray:
        """∇f, shape (..., 3)."""
        return -(np.sin(self._theta(points)) * self._a) @ self._w

    def hessian(self, points) -> np.ndarray:
        """The Hessian of f, shape (..., 3, 3)."""
        c = np.cos(self._theta(points)) * self._a
        return -np.einsum("...k,ki,kj->...ij", c, self._w, self._w)

    def third_directional(self, points, d) -> np.ndarray:
        """d³/dt³ f(p + t d) at t = 0, exactly: Σ a (ω·d)³ sin(ω·p + φ). ``d`` is used as given."""
        s = self._along(d)
        return (np.sin(self._theta(points)) * s**3) @ self._a

    def derivative_bounds(self, d) -> tuple[float, float, float, float]:
        """Σ|a_k||ω_k·d|ⁿ for n = 1, 2, 3, 4: bounds on |dⁿ/dtⁿ f(p + t d)| for every p and t."""
        s = np.abs(self._along(np.asarray(d, dtype=np.float64).reshape(3)))
        b1, b2, b3, b4 = (float(np.sum(self._a * s**n)) for n in (1, 2, 3, 4))
        return b1, b2, b3, b4

    def lipschitz(self) -> float:
        """Σ|a_k||ω_k|, a bound on |∇f| everywhere."""
        return float(np.sum(self._a * np.linalg.norm(self._w, axis=1)))

    def period(self) -> tuple[float, float, float]:
        """The least period along each axis: 2π / gcd of that axis' nonzero frequency components.

        Raises :class:`FormulaError` when f does not vary along an axis (it is then not
        triply periodic).
        """
        out = []
        for i, axis in enumerate(_AXES):
            comps = [abs(t.frequency[i]) for t in self.terms if t.frequency[i]]
            if not comps:
                raise FormulaError(f"the formula must depend on x, y and z; it does not vary with {axis}")
            lcm = math.lcm(*(c.denominator for c in comps))
            g = Fraction(math.gcd(*(int(c * lcm) for c in comps)), lcm)
            out.append(_TAU * g.denominator / g.numerator)
        return out[0], out[1], out[2]

    # -- serialisation ---------------------------------------------------------------------

    def to_dict(self) -> dict:
        """A JSON-safe dict; frequency components are ints or strings like ``"1/2"``."""

        def component(c: Fraction):
            return int(c) if c.denominator == 1 else f"{c.numerator}/{c.denominator}"

        return {
            "constant": self.constant,
            "terms": [
                {"amplitude": t.amplitude, "frequency": [component(c) for c in t.frequency], "phase": t.phase} for t in self.terms
            ],
        }

    @classmethod
    def from_dict(cls, data) -> "TrigPoly":
        """The inverse of :meth:`to_dict`, validating strictly; any problem is a :class:`FormulaError`."""
        if not isinstance(data, dict):
            raise FormulaError(f"a stored field must be an object, not {type(data).__name__}")
        if set(data) != {"constant", "terms"}:
            raise FormulaError(f"a stored field has exactly the keys 'constant' and 'terms', not {sorted(map(str, data))}")
        constant = _stored_number(data["constant"], "the constant")
        terms = data["terms"]
        if not isinstance(terms, list):
            raise FormulaError(f"'terms' must be a list, not {type(terms).__name__}")
        if not terms:
            raise FormulaError("a stored field needs at least one term")
        if len(terms) > MAX_TERMS:
            raise FormulaError(f"a stored field has {len(terms)} terms; the limit is {MAX_TERMS}")
        built = []
        for n, term in enumerate(terms):
            where = f"term {n}"
            if not isinstance(term, dict):
                raise FormulaError(f"{where} must be an object, not {type(term).__name__}")
            if set(term) != {"amplitude", "frequency", "phase"}:
                raise FormulaError(f"{where} has exactly the keys 'amplitude', 'frequency' and 'phase'")
            a = _stored_number(term["amplitude"], f"the amplitude of {where}")
            phi = _stored_number(term["phase"], f"the phase of {where}")
            w = term["frequency"]
            if not isinstance(w, list) or len(w) != 3:
                raise FormulaError(f"the frequency of {where} must be a list of three components")
            built.append(
                Term(a, (_stored_component(w[0], where), _stored_component(w[1], where), _stored_component(w[2], where)), phi)
            )
        poly = cls(tuple(built), constant)
        _check_poly(poly, None)
        return poly

    # -- text ------------------------------------------------------------------------------

    def describe(self) -> str:
        """The expanded form as text that :func:`parse` reads back, e.g.
        ``0.5 cos(x + y - 1.5708) + 2 sin(2x) - 0.15`` (six significant digits)."""
        parts = []
        for t in self.terms:
            arg = _describe_linear(t.frequency)
            phi = t.phase
            sign, fn = "+", "cos"
            if abs(phi) < 1e-12:
                phi = 0.0
            elif abs(phi - math.pi) < 1e-12:
                sign, phi = "-", 0.0
            elif abs(phi + math.pi / 2) < 1e-12:
                fn, phi = "sin", 0.0
            elif abs(phi - math.pi / 2) < 1e-12:
                sign, fn, phi = "-", "sin", 0.0
            if phi:
                arg += f" {'-' if phi < 0 else '+'} {abs(phi):.6g}"
            amp = "" if abs(t.amplitude - 1.0) < 5e-7 else f"{t.amplitude:.6g} "
            parts.append((sign, f"{amp}{fn}({arg})"))
        if self.constant or not parts:
            parts.append(("-" if self.constant < 0 else "+", f"{abs(self.constant):.6g}"))
        text = ("-" if parts[0][0] == "-" else "") + parts[0][1]
        for sign, part in parts[1:]:
            text += f" {sign} {part}"
        return text


def _describe_linear(w) -> str:
    text = ""
    for c, axis in zip(w, _AXES):
        if not c:
            continue
        m = abs(c)
        num = "" if m.numerator == 1 else str(m.numerator)
        piece = f"{num}{axis}" + ("" if m.denominator == 1 else f"/{m.denominator}")
        if not text:
            text = ("-" if c < 0 else "") + piece
        else:
            text += f" {'-' if c < 0 else '+'} {piece}"
    return text


def _stored_number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FormulaError(f"{what} must be a number, not {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value):
        raise FormulaError(f"{what} must be finite")
    if abs(value) > MAX_COEFFICIENT:
        raise FormulaError(f"{what} is {value:g}; the limit is {MAX_COEFFICIENT:g} in size")
    return value


_STORED_FRACTION = re.compile(r"-?[0-9]{1,12}(/[0-9]{1,12})?")


def _stored_component(value, where: str) -> Fraction:
    if isinstance(value, bool) or not isinstance(value, (int, str)):
        raise FormulaError(f"a frequency component of {where} must be an int or a string like '1/2', not {type(value).__name__}")
    if isinstance(value, str):
        if not _STORED_FRACTION.fullmatch(value):
            raise FormulaError(f"a frequency component of {where} must look like '3' or '-1/2', not {value[:20]!r}")
        num, _, den = value.partition("/")
        if den and int(den) == 0:
            raise FormulaError(f"a frequency component of {where} has denominator 0")
        return Fraction(int(num), int(den) if den else 1)
    return Fraction(value)


def _check_poly(poly: TrigPoly, position: int | None) -> None:
    """The limits every usable field meets (shared by :func:`parse` and :meth:`TrigPoly.from_dict`)."""
    if not poly.terms:
        raise FormulaError(f"the formula reduces to the constant {poly.constant:.6g}; it must depend on x, y and z", position)
    if len(poly.terms) > MAX_TERMS:
        raise FormulaError(f"the field has {len(poly.terms)} terms; the limit is {MAX_TERMS}", position)
    if abs(poly.constant) > MAX_COEFFICIENT:
        raise FormulaError(f"the constant is {poly.constant:.6g}; the limit is {MAX_COEFFICIENT:g} in size", position)
    for t in poly.terms:
        if t.amplitude > MAX_COEFFICIENT:
            raise FormulaError(f"an amplitude is {t.amplitude:.6g}; the limit is {MAX_COEFFICIENT:g}", position)
        for c, axis in zip(t.frequency, _AXES):
            if abs(c) > MAX_FREQUENCY:
                raise FormulaError(f"the frequency {c} in {axis} is above the limit of {MAX_FREQUENCY}", position)
            if c.denominator > MAX_DENOMINATOR:
                raise FormulaError(
                    f"the frequency {c} in {axis} has a denominator above the limit of {MAX_DENOMINATOR}", position
                )


# ----------------------------------------------------------------------------------------------
# Parsing

_NUMBER = re.compile(r"[0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?|\.[0-9]+(?:[eE][+-]?[0-9]+)?")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_WORDS = re.compile(r"(?:sin|cos|pi|[xyz]|[0-9]+)+")
_WORD = re.compile(r"sin|cos|pi|[xyz]|[0-9]+")
_FUNCTIONS = ("sin", "cos")
_VARIABLES = ("x", "y", "z")
_ALLOWED = "numbers, x, y, z, pi, sin, cos, + - * / ^, parentheses and spaces"
_OTHER_FUNCTIONS = {
    "tan",
    "cot",
    "sec",
    "csc",
    "sqrt",
    "exp",
    "log",
    "ln",
    "abs",
    "pow",
    "min",
    "max",
    "floor",
    "ceil",
    "sinh",
    "cosh",
    "tanh",
    "asin",
    "acos",
    "atan",
    "arcsin",
    "arccos",
    "arctan",
    "sign",
    "mod",
    "fract",
    "round",
}


@dataclass
class _Token:
    kind: str  # "num", "name", "op", "(", ")", "end", or "bad" (text is the error)
    text: str
    pos: int
    value: float = 0.0


def _tokenize(text: str) -> list[_Token]:
    """The tokens; the first character that cannot start one ends the list with a "bad" token
    holding its error, raised only when the parser reaches it (so errors come in reading order)."""
    tokens: list[_Token] = []
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        if ch in " \t":
            i += 1
            continue
        if ch in "0123456789" or (ch == "." and i + 1 < n and text[i + 1] in "0123456789"):
            m = _NUMBER.match(text, i)
            assert m is not None
            value = float(m.group())
            if not math.isfinite(value):
                return tokens + [_Token("bad", f"the number {m.group()[:30]} is too large (numbers must be finite)", i)]
            tokens.append(_Token("num", m.group(), i, value))
            i = m.end()
            continue
        if ch.isascii() and (ch.isalpha() or ch == "_"):
            m = _NAME.match(text, i)
            assert m is not None
            tokens.append(_Token("name", m.group(), i))
            i = m.end()
            continue
        if ch in "+-*/^":
            if ch == "*" and text.startswith("**", i):
                return tokens + [_Token("bad", "use ^ for powers, not **", i)]
            tokens.append(_Token("op", ch, i))
            i += 1
            continue
        if ch in "()":
            tokens.append(_Token(ch, ch, i))
            i += 1
            continue
        return tokens + [_Token("bad", f"unexpected character {ch!r} (allowed: {_ALLOWED})", i)]
    tokens.append(_Token("end", "", n))
    return tokens


class _Affine:
    """w·p + b with float coefficients: a value that may only become the argument of sin or cos."""

    __slots__ = ("w", "b", "pos", "var")

    def __init__(self, w, b, pos, var):
        self.w, self.b, self.pos, self.var = w, b, pos, var


class _Poly:
    """const + Σ Re(c · e^{i(n/den)·p}): frequencies as integer triples over a common denominator,
    canonical (first nonzero component positive), phasors complex."""

    __slots__ = ("den", "terms", "const")

    def __init__(self, den: int, terms: dict, const: float):
        self.den, self.terms, self.const = den, terms, const


def _canonical(n, c):
    a, b, d = n
    if a < 0 or (a == 0 and (b < 0 or (b == 0 and d < 0))):
        return (-a, -b, -d), c.conjugate()
    return n, c


def _rescale(p: _Poly, den: int) -> dict:
    if p.den == den:
        return p.terms
    k = den // p.den
    return {(a * k, b * k, d * k): c for (a, b, d), c in p.terms.items()}


class _Parser:
    def __init__(self, text: str):
        self.text = text
        self.tokens = _tokenize(text)
        self.i = 0
        self.depth = 0
        self.trig = 0  # how many sin/cos arguments we are inside
        self.work = 0

    # -- tokens --------------------------------------------------------------------------------

    @property
    def tok(self) -> _Token:
        t = self.tokens[self.i]
        if t.kind == "bad":
            raise FormulaError(t.text, t.pos)
        return t

    def advance(self) -> _Token:
        t = self.tok
        self.i += 1
        return t

    def enter(self, pos: int):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise FormulaError(f"the formula nests deeper than the limit of {MAX_DEPTH} levels", pos)

    def describe_token(self, t: _Token) -> str:
        return "the end of the formula" if t.kind == "end" else repr(t.text)

    # -- grammar -------------------------------------------------------------------------------
    # sum     := product (('+' | '-') product)*
    # product := unary (('*' | '/') unary | <implicit> power)*     implicit: before a name or '('
    # unary   := ('+' | '-') unary | power
    # power   := primary ['^' digits]
    # primary := number | 'pi' | 'x' | 'y' | 'z' | '(' sum ')' | fn '(' sum ')' | fn bare
    # bare    := [number] {'pi'} ['x' | 'y' | 'z']                 (cos 2x, cos x, cos pi)

    def parse(self):
        value = self.sum()
        t = self.tok
        if t.kind == ")":
            raise FormulaError("this ')' has no matching '('", t.pos)
        if t.kind != "end":
            raise FormulaError(f"expected an operator before {self.describe_token(t)}", t.pos)
        return value

    def sum(self):
        left = self.product()
        while self.tok.kind == "op" and self.tok.text in "+-":
            op = self.advance()
            right = self.product()
            left = self.add(left, right, -1.0 if op.text == "-" else 1.0, op.pos)
        return left

    def product(self):
        left = self.unary()
        while True:
            t = self.tok
            if t.kind == "op" and t.text in "*/":
                self.advance()
                right = self.unary()
                left = self.mul(left, right, t.pos) if t.text == "*" else self.div(left, right, t.pos)
            elif t.kind in ("name", "("):
                left = self.mul(left, self.power(), t.pos)
            elif t.kind == "num":
                raise FormulaError("a number cannot follow here without an operator (write * between factors)", t.pos)
            else:
                return left

    def unary(self):
        t = self.tok
        if t.kind == "op" and t.text in "+-":
            self.advance()
            self.enter(t.pos)
            value = self.unary()
            self.depth -= 1
            return value if t.text == "+" else self.mul(-1.0, value, t.pos)
        return self.power()

    def power(self):
        start = self.tok.pos
        base, bare = self.primary()
        t = self.tok
        if not (t.kind == "op" and t.text == "^"):
            return base
        if bare:
            raise FormulaError("a power after sin or cos without parentheses is ambiguous; write (cos x)^2 or cos(x)^2", t.pos)
        self.advance()
        e = self.tok
        if e.kind != "num" or not e.text.isdigit():
            raise FormulaError(f"the exponent must be a whole number from 0 to {MAX_POWER} written in digits", e.pos)
        n = int(e.text)
        if n > MAX_POWER:
            raise FormulaError(f"the exponent {n} is above the limit of {MAX_POWER}", e.pos)
        self.advance()
        if self.tok.kind == "op" and self.tok.text == "^":
            raise FormulaError("repeated powers are ambiguous; add parentheses", self.tok.pos)
        return self.pow(base, n, t.pos, start)

    def primary(self):
        t = self.tok
        if t.kind == "num":
            self.advance()
            return t.value, False
        if t.kind == "(":
            self.advance()
            self.enter(t.pos)
            value = self.sum()
            self.close(t)
            self.depth -= 1
            return value, False
        if t.kind == "name":
            name = t.text
            if name == "pi":
                self.advance()
                return math.pi, False
            if name in _VARIABLES:
                self.advance()
                return self.variable(t), False
            if name in _FUNCTIONS:
                return self.function(t)
            raise FormulaError(self.unknown_name(name), t.pos)
        if t.kind == ")":
            raise FormulaError("expected a number, x, y, z, pi, sin, cos or '(' before ')'", t.pos)
        if t.kind == "end":
            raise FormulaError("the formula ends where a number, x, y, z, pi, sin, cos or '(' is expected", t.pos)
        raise FormulaError(f"expected a number, x, y, z, pi, sin, cos or '(' before {t.text!r}", t.pos)

    def close(self, opening: _Token):
        t = self.tok
        if t.kind == ")":
            self.advance()
            return
        if t.kind == "end":
            raise FormulaError(f"the '(' at column {opening.pos} is never closed", t.pos)
        raise FormulaError(f"expected ')' or an operator before {self.describe_token(t)}", t.pos)

    def unknown_name(self, name: str) -> str:
        if name in _OTHER_FUNCTIONS:
            return f"{name!r} is not allowed (functions: sin, cos)"
        if _WORDS.fullmatch(name):
            words = " ".join(_WORD.findall(name))
            return f"{name!r} is not a name; write {words!r} with spaces (names: x, y, z, pi; functions: sin, cos)"
        return f"{name[:30]!r} is not allowed (names: x, y, z, pi; functions: sin, cos)"

    def variable(self, t: _Token) -> _Affine:
        w = [0.0, 0.0, 0.0]
        w[_VARIABLES.index(t.text)] = 1.0
        return _Affine(tuple(w), 0.0, t.pos, t.text)

    def function(self, t: _Token):
        self.advance()
        self.enter(t.pos)
        self.trig += 1
        arg_pos = self.tok.pos
        if self.tok.kind == "(":
            opening = self.advance()
            arg = self.sum()
            self.close(opening)
            bare = False
        else:
            arg = self.bare(t)
            bare = True
        self.trig -= 1
        self.depth -= 1
        return self.apply(t.text, arg, t.pos, arg_pos), bare

    def bare(self, fn: _Token):
        """The argument of ``cos 2x``: an optional number, any ``pi``, an optional variable."""
        value, seen = 1.0, False
        if self.tok.kind == "num":
            value, seen = self.advance().value, True
        while self.tok.kind == "name" and self.tok.text == "pi":
            self.advance()
            value, seen = value * math.pi, True
        if self.tok.kind == "name" and self.tok.text in _VARIABLES:
            var = self.advance()
            return self.mul(value, self.variable(var), var.pos)
        if not seen:
            raise FormulaError(
                f"expected '(' or an argument like 2x after {fn.text!r}, found {self.describe_token(self.tok)}", self.tok.pos
            )
        return value

    # -- values --------------------------------------------------------------------------------
    # A value is a float (a constant), an _Affine (only inside sin/cos) or a _Poly.

    def outside(self, a: _Affine) -> FormulaError:
        if self.trig:
            return FormulaError("the argument of sin and cos must be linear in x, y and z (like 2x - y + pi/3)", a.pos)
        return FormulaError(f"{a.var} may appear only inside sin or cos", a.pos)

    def const(self, value: float, pos: int) -> float:
        if not math.isfinite(value):
            raise FormulaError("a value here overflows (numbers must be finite)", pos)
        return value

    def poly(self, value) -> _Poly:
        return value if isinstance(value, _Poly) else _Poly(1, {}, float(value))

    def tidy(self, den: int, terms: dict, const: float, pos: int) -> _Poly:
        """Drop cancellation residue, check the limits."""
        if not math.isfinite(const) or not all(math.isfinite(c.real) and math.isfinite(c.imag) for c in terms.values()):
            raise FormulaError("a value here overflows (numbers must be finite)", pos)
        scale = abs(const) + sum(abs(c) for c in terms.values())
        cut = _RESIDUE * scale
        terms = {n: c for n, c in terms.items() if abs(c) > cut}
        if len(terms) > MAX_TERMS:
            raise FormulaError(f"the expansion has more than {MAX_TERMS} terms (the limit)", pos)
        return _Poly(den, terms, const)

    def add(self, a, b, sign: float, pos: int):
        if isinstance(a, float) and isinstance(b, float):
            return self.const(a + sign * b, pos)
        if isinstance(a, _Affine) or isinstance(b, _Affine):
            for v in (a, b):
                if isinstance(v, _Poly):
                    raise self.outside(a if isinstance(a, _Affine) else b)
            if isinstance(a, float):
                a = _Affine((0.0, 0.0, 0.0), a, b.pos, b.var)
            if isinstance(b, float):
                b = _Affine((0.0, 0.0, 0.0), b, a.pos, a.var)
            w = tuple(p + sign * q for p, q in zip(a.w, b.w))
            first = a if any(a.w) else b
            result = _Affine(w, self.const(a.b + sign * b.b, pos), first.pos, first.var)
            return result if any(w) else result.b
        a, b = self.poly(a), self.poly(b)
        den = math.lcm(a.den, b.den)
        terms = dict(_rescale(a, den))
        for n, c in _rescale(b, den).items():
            terms[n] = terms.get(n, 0j) + sign * c
        return self.tidy(den, terms, a.const + sign * b.const, pos)

    def mul(self, a, b, pos: int):
        if isinstance(a, float) and isinstance(b, float):
            return self.const(a * b, pos)
        if isinstance(b, float):
            a, b = b, a
        if isinstance(a, float):  # constant times an affine form or a polynomial
            if isinstance(b, _Affine):
                w = tuple(a * c for c in b.w)
                result = _Affine(w, self.const(a * b.b, pos), b.pos, b.var)
                return result if any(w) else result.b
            return self.tidy(b.den, {n: a * c for n, c in b.terms.items()}, a * b.const, pos)
        for v in (a, b):
            if isinstance(v, _Affine):
                raise self.outside(v)
        return self.product_of(a, b, pos)

    def product_of(self, a: _Poly, b: _Poly, pos: int) -> _Poly:
        den = math.lcm(a.den, b.den)
        ta, tb = _rescale(a, den), _rescale(b, den)
        self.work += len(ta) * len(tb)
        if self.work > MAX_EXPANSION_WORK:
            raise FormulaError(f"the formula takes too much work to expand (more than {MAX_EXPANSION_WORK} term products)", pos)
        limit = MAX_FREQUENCY * den
        const = a.const * b.const
        terms: dict = {}
        for n, c in ta.items():
            terms[n] = terms.get(n, 0j) + b.const * c
        for n, c in tb.items():
            terms[n] = terms.get(n, 0j) + a.const * c
        get = terms.get
        for (a1, a2, a3), c in ta.items():
            for (b1, b2, b3), e in tb.items():
                # Re(c e^{iA}) Re(e e^{iB}) = ½ Re(c e e^{i(A+B)}) + ½ Re(c ē e^{i(A−B)})
                s = (a1 + b1, a2 + b2, a3 + b3)
                if abs(s[0]) > limit or abs(s[1]) > limit or abs(s[2]) > limit:
                    raise FormulaError(f"a frequency of the expansion is above the limit of {MAX_FREQUENCY}", pos)
                terms[s] = get(s, 0j) + 0.5 * c * e
                n, v = _canonical((a1 - b1, a2 - b2, a3 - b3), 0.5 * c * e.conjugate())
                if n == (0, 0, 0):
                    const += v.real
                else:
                    terms[n] = get(n, 0j) + v
            if len(terms) > 4 * MAX_TERMS:
                raise FormulaError(f"the expansion has more than {MAX_TERMS} terms (the limit)", pos)
        return self.tidy(den, terms, const, pos)

    def div(self, a, b, pos: int):
        if not isinstance(b, float):
            raise FormulaError("division is only by a constant (like /2 or /pi)", pos)
        if b == 0.0:
            raise FormulaError("division by zero", pos)
        return self.mul(a, self.const(1.0 / b, pos), pos)

    def pow(self, base, n: int, pos: int, start: int):
        if isinstance(base, float):
            try:
                return self.const(base**n, pos)
            except OverflowError:
                raise FormulaError("a value here overflows (numbers must be finite)", pos) from None
        if n == 0:
            return 1.0
        if n == 1:
            return base
        if isinstance(base, _Affine):
            raise self.outside(base)
        result = base
        for _ in range(n - 1):
            result = self.product_of(result, base, pos)
        return result

    def apply(self, fn: str, arg, pos: int, arg_pos: int):
        if isinstance(arg, float):
            return self.const(math.cos(arg) if fn == "cos" else math.sin(arg), pos)
        if isinstance(arg, _Poly):
            raise FormulaError(f"sin and cos cannot be nested: the argument of {fn} must be linear in x, y and z", arg_pos)
        w = []
        for c, axis in zip(arg.w, _AXES):
            f = Fraction(c).limit_denominator(MAX_DENOMINATOR)
            if abs(float(f) - c) > _RATIONAL_TOLERANCE:
                raise FormulaError(
                    f"the frequency {c:.12g} of {axis} must be rational (a fraction with denominator at most {MAX_DENOMINATOR})",
                    arg_pos,
                )
            if abs(f) > MAX_FREQUENCY:
                raise FormulaError(f"the frequency {f} of {axis} is above the limit of {MAX_FREQUENCY}", arg_pos)
            w.append(f)
        den = math.lcm(*(f.denominator for f in w))
        n = tuple(int(f * den) for f in w)
        phi = arg.b
        # cos(u + φ) has the phasor e^{iφ}; sin(u + φ) = cos(u + φ − π/2) has −i·e^{iφ}.
        c = complex(math.cos(phi), math.sin(phi)) if fn == "cos" else complex(math.sin(phi), -math.cos(phi))
        n, c = _canonical(n, c)
        return _Poly(den, {n: c}, 0.0)


def parse(text: str) -> TrigPoly:
    """The :class:`TrigPoly` of a formula (see the module docstring for the grammar).

    Raises :class:`FormulaError` (with the column) for anything it cannot read, for x, y or z
    outside sin and cos, for non-linear or irrational arguments, for formulas that reduce to a
    constant, and past the limits: :data:`MAX_FORMULA_LENGTH` characters, :data:`MAX_TERMS`
    terms at any step, exponents above :data:`MAX_POWER`, nesting deeper than
    :data:`MAX_DEPTH`, frequency components above :data:`MAX_FREQUENCY` or with denominators
    above :data:`MAX_DENOMINATOR`, coefficients above :data:`MAX_COEFFICIENT`, and more than
    :data:`MAX_EXPANSION_WORK` term products.
    """
    if not isinstance(text, str):
        raise FormulaError(f"a formula must be a string, not {type(text).__name__}")
    if len(text) > MAX_FORMULA_LENGTH:
        raise FormulaError(f"the formula is {len(text)} characters long; the limit is {MAX_FORMULA_LENGTH}", MAX_FORMULA_LENGTH)
    if not text.strip(" \t"):
        raise FormulaError("the formula is empty", 0)
    parser = _Parser(text)
    value = parser.parse()
    if isinstance(value, _Affine):
        raise parser.outside(value)
    if isinstance(value, float):
        raise FormulaError(f"the formula is the constant {value:.6g}; it must depend on x, y and z", 0)
    terms = tuple(
        Term(
            abs(c), (Fraction(n[0], value.den), Fraction(n[1], value.den), Fraction(n[2], value.den)), math.atan2(c.imag, c.real)
        )
        for n, c in value.terms.items()
    )
    poly = TrigPoly(terms, value.const)
    _check_poly(poly, 0)
    return poly


# ----------------------------------------------------------------------------------------------
# The classical nodal surfaces


@dataclass(frozen=True)
class NodalSurface:
    """A named nodal surface ``f = level``; ``level_range`` holds levels whose set is not empty
    (strictly inside the field's minimum and maximum)."""

    name: str
    formula: str
    level_range: tuple[float, float]
    standard_level: float
    meaning: str
    reference: str

    def poly(self) -> TrigPoly:
        """The parsed field (cached)."""
        cached = _BUILTIN_POLYS.get(self.formula)
        if cached is None:
            cached = _BUILTIN_POLYS[self.formula] = parse(self.formula)
        return cached


_BUILTIN_POLYS: dict[str, TrigPoly] = {}

_NESPER = "von Schnering & Nesper 1991, Z. Phys. B 83, 407-412 (nodal surfaces)"

# Minimum and maximum of each field over its period cell (2π along each axis), found by float64
# sampling on a 96³ grid and Newton refinement of the 200 best samples; each level range lies
# strictly inside them (by about 2% of the span), so every level in it is attained.
#   schwarz         [-3, 3]              gyroid          [-1.5, 1.5]
#   schwarz-d       [-√2, √2]            neovius         [-13, 13]    (at (π, π, π) and 0)
#   iwp             [-5, 3]              fischer-koch-s  [-√2, √2]
#   lidinoid        [-1.35, 1.15]        split-p         [-1.8, 1.81]
BUILTINS: dict[str, NodalSurface] = {
    s.name: s
    for s in (
        NodalSurface(
            "schwarz",
            "cos x + cos y + cos z",
            (-2.95, 2.95),
            0.0,
            "Schwarz's primitive (P) surface, nodal approximation; |level| < 1 keeps the P topology",
            f"Schwarz 1890, Gesammelte Mathematische Abhandlungen; {_NESPER}",
        ),
        NodalSurface(
            "gyroid",
            "sin x cos y + sin y cos z + sin z cos x",
            (-1.45, 1.45),
            0.0,
            "Schoen's gyroid, nodal approximation",
            f"Schoen 1970, NASA TN D-5541; {_NESPER}",
        ),
        NodalSurface(
            "schwarz-d",
            "sin x sin y sin z + sin x cos y cos z + cos x sin y cos z + cos x cos y sin z",
            (-1.38, 1.38),
            0.0,
            "Schwarz's diamond (D) surface, nodal approximation",
            f"Schwarz 1890, Gesammelte Mathematische Abhandlungen; {_NESPER}",
        ),
        NodalSurface(
            "neovius",
            "3(cos x + cos y + cos z) + 4 cos x cos y cos z",
            (-12.8, 12.8),
            0.0,
            "Neovius's surface (C(P)), nodal approximation",
            f"Neovius 1883, Bestimmung zweier speciellen periodischen Minimalflächen; {_NESPER}",
        ),
        NodalSurface(
            "iwp",
            "2(cos x cos y + cos y cos z + cos z cos x) - (cos 2x + cos 2y + cos 2z)",
            (-4.9, 2.9),
            0.0,
            "Schoen's I-WP surface, nodal approximation",
            f"Schoen 1970, NASA TN D-5541; {_NESPER}",
        ),
        NodalSurface(
            "fischer-koch-s",
            "cos 2x sin y cos z + cos x cos 2y sin z + sin x cos y cos 2z",
            (-1.38, 1.38),
            0.0,
            "Fischer and Koch's S surface, nodal approximation",
            f"Fischer & Koch 1989, Z. Kristallogr. 179; {_NESPER}",
        ),
        NodalSurface(
            "lidinoid",
            "0.5(sin 2x cos y sin z + sin 2y cos z sin x + sin 2z cos x sin y)"
            " - 0.5(cos 2x cos 2y + cos 2y cos 2z + cos 2z cos 2x) + 0.15",
            (-1.3, 1.1),
            0.0,
            "Lidin's lidinoid, nodal approximation",
            "Lidin & Larsson 1990, J. Chem. Soc. Faraday Trans. 86; "
            "Wohlgemuth et al. 2001, Macromolecules 34, 6083-6089; Lord & Mackay 2003, Current Science 85, 346-362",
        ),
        NodalSurface(
            "split-p",
            "1.1(sin 2x sin z cos y + sin 2y sin x cos z + sin 2z sin y cos x)"
            " - 0.2(cos 2x cos 2y + cos 2y cos 2z + cos 2z cos 2x) - 0.4(cos 2x + cos 2y + cos 2z)",
            (-1.75, 1.76),
            0.0,
            "Split P surface, nodal approximation",
            "Lord & Mackay 2003, Current Science 85, 346-362; Wohlgemuth et al. 2001, Macromolecules 34, 6083-6089",
        ),
    )
}


# ----------------------------------------------------------------------------------------------
# GLSL

_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


def glsl_float(value: float) -> str:
    """A GLSL float literal of ``value`` at repr precision, valid in GLSL 3.30 and ES 3.00."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError("GLSL has no literal for a non-finite value")
    text = repr(value + 0.0)
    mantissa, e, exponent = text.partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    return mantissa + (f"e{exponent}" if e else "")


def _vec3(values) -> str:
    return "vec3(" + ", ".join(glsl_float(float(v)) for v in values) + ")"


def _phase(phi: float) -> str:
    if phi == 0.0:
        return ""
    return f" {'-' if phi < 0 else '+'} {glsl_float(abs(phi))}"


def glsl_functions(poly: TrigPoly, prefix: str) -> str:
    """GLSL for ``poly``, valid in ``#version 330 core`` and ``#version 300 es``:

    ``float {prefix}_field(vec3 p)``, ``vec3 {prefix}_gradient(vec3 p)``,
    ``mat3 {prefix}_hessian(vec3 p)``, ``float {prefix}_third(vec3 p, vec3 d)`` (the third
    derivative along d), ``vec4 {prefix}_bounds(vec3 d)`` (Σ|a_k||ω_k·d|ⁿ for n = 1..4) and
    ``float {prefix}_lipschitz()``. Up to :data:`STRAIGHT_LINE_TERMS` terms the code is straight
    line; above, the terms are ``const`` arrays and the functions loop over them.
    """
    if not isinstance(poly, TrigPoly):
        raise TypeError(f"poly must be a TrigPoly, not {type(poly).__name__}")
    if not isinstance(prefix, str) or not _IDENTIFIER.fullmatch(prefix) or "__" in prefix or prefix.startswith("gl_"):
        raise ValueError(f"prefix must be a GLSL identifier without '__' or 'gl_', not {prefix!r}")
    P = prefix
    c0 = glsl_float(poly.constant)
    lip = glsl_float(poly.lipschitz())
    terms = poly.terms
    if len(terms) <= STRAIGHT_LINE_TERMS:
        field, grad, hess, third, bounds = [], [], [], [], []
        for k, t in enumerate(terms):
            a = glsl_float(t.amplitude)
            arg = f"dot({P}_w{k}, p){_phase(t.phase)}"
            field.append(f"    f += {a} * cos({arg});")
            grad.append(f"    g -= ({a} * sin({arg})) * {P}_w{k};")
            hess.append(f"    h -= ({a} * cos({arg})) * outerProduct({P}_w{k}, {P}_w{k});")
            third.append(f"    s = dot({P}_w{k}, d); t += {a} * sin({arg}) * (s * s * s);")
            bounds.append(f"    s = abs(dot({P}_w{k}, d)); b += {a} * vec4(s, s * s, s * s * s, s * s * s * s);")
        consts = "".join(f"const vec3 {P}_w{k} = {_vec3(float(c) for c in t.frequency)};\n" for k, t in enumerate(terms))
        body = lambda lines: "\n".join(lines) + ("\n" if lines else "")  # noqa: E731
        return (
            f"// {P}: {len(terms)} terms, generated by raymarch.model.trigpoly\n"
            f"{consts}"
            f"float {P}_field(vec3 p) {{\n    float f = {c0};\n{body(field)}    return f;\n}}\n"
            f"vec3 {P}_gradient(vec3 p) {{\n    vec3 g = vec3(0.0);\n{body(grad)}    return g;\n}}\n"
            f"mat3 {P}_hessian(vec3 p) {{\n    mat3 h = mat3(0.0);\n{body(hess)}    return h;\n}}\n"
            f"float {P}_third(vec3 p, vec3 d) {{\n    float t = 0.0;\n    float s;\n{body(third)}    return t;\n}}\n"
            f"vec4 {P}_bounds(vec3 d) {{\n    vec4 b = vec4(0.0);\n    float s;\n{body(bounds)}    return b;\n}}\n"
            f"float {P}_lipschitz() {{\n    return {lip};\n}}\n"
        )
    n = len(terms)
    ws = ",\n    ".join(_vec3(float(c) for c in t.frequency) for t in terms)
    amps = ",\n    ".join(glsl_float(t.amplitude) for t in terms)
    phis = ",\n    ".join(glsl_float(t.phase) for t in terms)
    loop = f"for (int k = 0; k < {P}_N; ++k)"
    arg = f"dot({P}_W[k], p) + {P}_PHI[k]"
    return (
        f"// {P}: {n} terms, generated by raymarch.model.trigpoly\n"
        f"const int {P}_N = {n};\n"
        f"const vec3 {P}_W[{n}] = vec3[{n}](\n    {ws});\n"
        f"const float {P}_A[{n}] = float[{n}](\n    {amps});\n"
        f"const float {P}_PHI[{n}] = float[{n}](\n    {phis});\n"
        f"float {P}_field(vec3 p) {{\n    float f = {c0};\n"
        f"    {loop} f += {P}_A[k] * cos({arg});\n    return f;\n}}\n"
        f"vec3 {P}_gradient(vec3 p) {{\n    vec3 g = vec3(0.0);\n"
        f"    {loop} g -= ({P}_A[k] * sin({arg})) * {P}_W[k];\n    return g;\n}}\n"
        f"mat3 {P}_hessian(vec3 p) {{\n    mat3 h = mat3(0.0);\n"
        f"    {loop} h -= ({P}_A[k] * cos({arg})) * outerProduct({P}_W[k], {P}_W[k]);\n    return h;\n}}\n"
        f"float {P}_third(vec3 p, vec3 d) {{\n    float t = 0.0;\n"
        f"    {loop} {{\n        float s = dot({P}_W[k], d);\n"
        f"        t += {P}_A[k] * sin({arg}) * (s * s * s);\n    }}\n    return t;\n}}\n"
        f"vec4 {P}_bounds(vec3 d) {{\n    vec4 b = vec4(0.0);\n"
        f"    {loop} {{\n        float s = abs(dot({P}_W[k], d));\n"
        f"        b += {P}_A[k] * vec4(s, s * s, s * s * s, s * s * s * s);\n    }}\n    return b;\n}}\n"
        f"float {P}_lipschitz() {{\n    return {lip};\n}}\n"
    )
