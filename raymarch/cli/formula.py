"""``raymarch formula EXPR``: a formula's normal form, period and step bounds, without drawing."""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..model.errors import ParameterError
from ..model.formula import parse
from ..model.nodal import common_period
from ..model.trigpoly import FormulaError


def _length(value: float) -> str:
    ratio = value / math.pi
    return f"{value:.6g} ({ratio:.6g} pi)" if abs(ratio - round(ratio, 6)) < 1e-9 else f"{value:.6g}"


def run(args: argparse.Namespace) -> int:
    """Print the expanded form of the formula, its periods and the bounds the tracer steps by."""
    try:
        poly = parse(args.expression)
        periods = poly.period()
    except FormulaError as error:
        raise ParameterError("formula", str(error)) from None
    print(f"f = {poly.describe()}")
    print(f"terms: {len(poly)}, constant {poly.constant:.6g}")
    print("period: " + ", ".join(f"{axis} {_length(p)}" for axis, p in zip("xyz", periods))
          + f"; the cell drawn is {_length(common_period(poly))} on a side")
    print(f"|grad f| <= {poly.lipschitz():.6g} (the global Lipschitz bound)")
    for axis, direction in zip("xyz", ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))):
        bounds = poly.derivative_bounds(direction)
        print(f"along {axis}: |f'| <= {bounds[0]:.6g}, |f''| <= {bounds[1]:.6g}, "
              f"|f'''| <= {bounds[2]:.6g}, |f''''| <= {bounds[3]:.6g}")
    return 0


def register_command(commands: Any) -> None:
    """Add ``raymarch formula`` to the subcommands."""
    formula = commands.add_parser("formula", help="expand a formula to its normal form and show its period and bounds")
    formula.add_argument("expression", metavar="EXPR", help="e.g. 'sin x cos y + sin y cos z + sin z cos x'")
    formula.set_defaults(run=run)
