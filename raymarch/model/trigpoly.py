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
:meth:`TrigPoly.lipschitz` the global gradient bound; :func:`raymarch.gl.nodal.glsl_functions` emits the same in
GLSL, together with the exact field, gradient, Hessian and third directional derivative.

**Formulas.** :func:`raymarch.model.formula.parse` reads a formula with a hand-written recursive-descent parser (no
``eval``, ``ast`` or ``compile``). It understands numbers (``2``, ``0.5``, ``1e-3``), ``pi``,
``x``, ``y``, ``z``, ``+ - * /``, ``^`` with a whole-number exponent, ``sin`` and ``cos`` with or
without parentheses (``cos 2x`` is cos(2x), ``sin x cos y`` is sin(x)·cos(y)), parentheses and
implicit multiplication (``2pi``, ``3cos(x)``, ``2(x + y)``). Every refusal is a
:class:`FormulaError` with the 0-based column of the problem and a one-line message. The limits
are the module constants :data:`MAX_FORMULA_LENGTH`, :data:`MAX_TERMS`, :data:`MAX_POWER`,
:data:`MAX_DEPTH`, :data:`MAX_FREQUENCY`, :data:`MAX_DENOMINATOR`, :data:`MAX_COEFFICIENT` and
:data:`MAX_EXPANSION_WORK`.

:data:`raymarch.model.nodal.BUILTINS` names the classical nodal surfaces (Schwarz P and D, the gyroid, Neovius,
I-WP, Fischer–Koch S, the lidinoid and split P) with the range of levels whose level set is
not empty.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

__all__ = ["MAX_COEFFICIENT", "MAX_DENOMINATOR", "MAX_DEPTH", "MAX_EXPANSION_WORK", "MAX_FORMULA_LENGTH",
           "MAX_FREQUENCY", "MAX_POWER", "MAX_TERMS", "FormulaError", "Term", "TrigPoly"]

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

    def __post_init__(self) -> None:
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

    def __post_init__(self) -> None:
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
                w, phi = (-w[0], -w[1], -w[2]), -phi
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

    def value_range(self) -> tuple[float, float]:
        """(constant − Σ|a_k|, constant + Σ|a_k|): every value f takes lies in it, so a level
        outside it has an empty level set."""
        reach = math.fsum(t.amplitude for t in self.terms)
        return self.constant - reach, self.constant + reach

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
