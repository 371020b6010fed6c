"""Formulas of the user's own, read by a grammar (never evaluated as Python) and expanded to the
normal form of :mod:`raymarch.model.trigpoly` by the product-to-sum identities."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from fractions import Fraction

from .trigpoly import (
    _AXES,
    _RATIONAL_TOLERANCE,
    _RESIDUE,
    MAX_DENOMINATOR,
    MAX_DEPTH,
    MAX_EXPANSION_WORK,
    MAX_FORMULA_LENGTH,
    MAX_FREQUENCY,
    MAX_POWER,
    MAX_TERMS,
    FormulaError,
    Term,
    TrigPoly,
    _check_poly,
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
