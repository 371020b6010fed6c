"""The classical nodal surfaces: Schwarz P and D, the gyroid, Neovius, I-WP, Fischer-Koch S, the
lidinoid and split P, each with its formula, levels and reference."""

from __future__ import annotations

from dataclasses import dataclass

from .formula import parse
from .trigpoly import TrigPoly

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
