"""``raymarch export-mesh``: the drawn sheet, solid or surface inside the clip box as a triangle
mesh (STL, PLY, OBJ or 3MF) for printing."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..model.errors import UsageError
from ..model.meshing import MAX_RESOLUTION, MIN_RESOLUTION
from ..printing.design import DENSITY_SHEETS, DesignOptions
from ..printing.export import DEFAULT_RESOLUTION, export_mesh, report
from .options import add_scene_options, inputs_of, parse_name, parse_real, scene_and_camera


def run(args: argparse.Namespace) -> int:
    """Mesh the scene the options describe and write it; print what the mesh is and measures."""
    scene, _ = scene_and_camera(args)
    out = Path(args.output)
    inputs = inputs_of(args, scene)
    design = DesignOptions(wall=args.wall, wall_grade=args.wall_grade, thickness_grade=args.thickness_grade,
                           density=args.density, density_sheet=args.density_sheet or "wall",
                           thickness_given=getattr(args, "thickness", None) is not None,
                           solid_given=getattr(args, "solid", None) is not None)
    if args.density_sheet is not None and args.density is None:
        raise UsageError("--density-sheet: it says what --density solves; give --density F too")
    result = export_mesh(scene, out, args.resolution, args.cell_size, args.backend, inputs=inputs, nozzle=args.nozzle,
                         min_body=args.min_body, report_path=None if args.report is None else Path(args.report),
                         design=design)
    for line in report(result, out):
        print(line)
    return 0


def register_command(commands: Any) -> None:
    """Add ``raymarch export-mesh`` to the subcommands."""
    export = commands.add_parser(
        "export-mesh", help="write the drawn sheet or solid as a watertight mesh (STL, PLY, OBJ, 3MF) for printing",
        description="Write what the scene draws inside its clip box as a triangle mesh. A sheet (--thickness) or a "
                    "solid (--solid) gives a closed, consistently oriented 2-manifold with outward normals: the level "
                    "set(s) and the caps on the box faces, with sharp box edges, every vertex on the exact surface or "
                    "box (within 0.001 grid steps), checked as written: no coincident vertices, zero-area or "
                    "intersecting triangles. A bare surface gives an open mesh.")
    export.add_argument("-o", "--output", type=parse_name, required=True, metavar="OUT",
                        help="the mesh file: .stl (binary), .ply (binary), .obj or .3mf (millimetres)")
    export.add_argument("--resolution", type=int, default=DEFAULT_RESOLUTION, metavar="N",
                        help=f"grid points per side of the clip cube, or along the longest side of a --box (the "
                             f"other sides get as many as keep the step at most that one's; default {DEFAULT_RESOLUTION}; "
                             f"{MIN_RESOLUTION}..{MAX_RESOLUTION}: the samples take N^3 x 4 bytes)")
    export.add_argument("--cell-size", type=parse_real, metavar="MM",
                        help="the size of one period in millimetres: coordinates are written in mm "
                             "(default: world units as they are; a .3mf needs it)")
    export.add_argument("--report", type=parse_name, metavar="FILE.json",
                        help="also write the printability report (volume, area, density with error bars, thinnest "
                             "wall, narrowest channel, bodies) as JSON")
    export.add_argument("--nozzle", type=parse_real, metavar="MM",
                        help="refuse a design whose thinnest wall is thinner than this nozzle (needs --cell-size)")
    export.add_argument("--min-body", type=parse_real, metavar="MM3",
                        help="drop bodies smaller than this volume (mm^3 with --cell-size, else cubic world units): "
                             "slivers the box cuts off")
    design = export.add_argument_group("design (instead of --thickness)")
    design.add_argument("--wall", type=parse_real, metavar="MM",
                        help="a sheet whose two faces are MM apart measured perpendicularly (needs --cell-size): "
                             "|d| < MM/2 with d the distance to f = c along the normal (to third order), not a level "
                             "offset; not with --thickness or --solid")
    design.add_argument("--wall-grade", metavar="AXIS:A,B",
                        help="a wall sheet graded linearly along AXIS (x, y or z) from A mm at the box's low face to "
                             "B mm at its high face (needs --cell-size), e.g. z:0.8,1.6")
    design.add_argument("--thickness-grade", metavar="AXIS:A,B",
                        help="the sheet |f - c| < T with T graded linearly along AXIS from A at the box's low face "
                             "to B at its high face (level units, as --thickness)")
    design.add_argument("--density", type=parse_real, metavar="F",
                        help="the sheet (or with --solid, the solid) filling the fraction F (0 < F < 1) of the box: "
                             "solves the wall (or --density-sheet thickness: T; with --solid: the level c) by "
                             "bisection on a float64 quadrature; the value is in the summary and the report")
    design.add_argument("--density-sheet", choices=list(DENSITY_SHEETS),
                        help="what --density solves for a sheet: a uniform perpendicular wall (default) or the level "
                             "offset T of |f - c| < T")
    add_scene_options(export, ("shape", "from-png", "backend"))  # a mesh has no camera, colours or tracing
    export.set_defaults(run=run)
