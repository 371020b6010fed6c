"""``raymarch sham [p|d|g]``: how sham each nodal sham is, measured against its true minimal surface."""

from __future__ import annotations

import argparse
from typing import Any

from ..model.minimal import MINIMAL, plus_minus, sham_table


def run(args: argparse.Namespace) -> int:
    """Print the table of one sham (or all three) against its true surface, every number with its error bar."""
    notes: list[str] = []
    for kind in (args.surface,) if args.surface else ("p", "d", "g"):
        table = sham_table(f"minimal-{kind}")
        print(f"{table.sham} against the true minimal surface minimal-{kind} "
              f"({MINIMAL[f'minimal-{kind}'].fit.terms} Fourier terms):")
        width = max(len(row[0]) for row in table.rows())
        rows = table.rows()
        left = max(len(row[1]) for row in rows)
        right = max(len(row[2]) for row in rows)
        print(f"  {'':{width}}  {'sham':>{left}}  {'true':>{right}}")
        for quantity, sham, true in rows:
            print(f"  {quantity:{width}}  {sham:>{left}}  {true:>{right}}")
        x, y, z = table.max_at
        print(f"  the largest distance, {plus_minus(table.max_distance, table.max_distance_error)} (absolute, 2 pi cell), "
              f"is at the exact point ({x:.5f}, {y:.5f}, {z:.5f}) ± {max(table.max_at_error, 5e-6):.0e}")
        notes = table.notes()
    print("How the numbers and their errors (±) were found:")
    for note in notes:
        print(f"  {note}")
    return 0


def register_command(commands: Any) -> None:
    """Add ``raymarch sham`` to the subcommands."""
    sham = commands.add_parser("sham", help="how far the nodal shams lie from the true Schwarz P, D and gyroid")
    sham.add_argument("surface", nargs="?", choices=["p", "d", "g"], help="one of them (default: all three)")
    sham.set_defaults(run=run)
