"""``raymarch sham [p|d|g]``: how sham each nodal sham is, measured against its true minimal surface."""

from __future__ import annotations

import argparse
from typing import Any

from ..model.minimal import MINIMAL, sham_table


def run(args: argparse.Namespace) -> int:
    """Print the table of one sham (or all three) against its true surface."""
    for kind in (args.surface,) if args.surface else ("p", "d", "g"):
        table = sham_table(f"minimal-{kind}")
        print(f"{table.sham} against the true minimal surface minimal-{kind} "
              f"({MINIMAL[f'minimal-{kind}'].fit.terms} Fourier terms):")
        width = max(len(row[0]) for row in table.rows())
        print(f"  {'':{width}}  {'sham':>10}  {'true':>10}")
        for quantity, sham, true in table.rows():
            print(f"  {quantity:{width}}  {sham:>10}  {true:>10}")
        x, y, z = table.max_at
        print(f"  the largest distance, {table.max_distance:.4g} (absolute, 2 pi cell), is at the exact point "
              f"({x:.5f}, {y:.5f}, {z:.5f})")
        print(f"  sham area by {table.area_method}")
    return 0


def register_command(commands: Any) -> None:
    """Add ``raymarch sham`` to the subcommands."""
    sham = commands.add_parser("sham", help="how far the nodal shams lie from the true Schwarz P, D and gyroid")
    sham.add_argument("surface", nargs="?", choices=["p", "d", "g"], help="one of them (default: all three)")
    sham.set_defaults(run=run)
