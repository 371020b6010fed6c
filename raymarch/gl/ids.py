"""Every id that Python and GLSL share, written once: the shaders receive them as ``#define``s.

Surface, tracer, curve and pattern ids come from the model's own tables; the outputs and modes
of the passes are defined here. :func:`glsl_ids` is what :mod:`raymarch.gl.shaders` prepends to
every program, so no shader defines an id of its own.
"""

from __future__ import annotations

from ..model.color import COLORMAPS
from ..model.curves import KINDS, MAX_CURVES
from ..model.nodal import COLOR_BY, NODAL_SHADER_ID
from ..model.scene import TEXTURE_KINDS, TEXTURE_MODES
from ..model.surfaces import SURFACES
from ..model.tracing import FLOOR_TRACER, TRACERS

#: What a pass of shaders/raymarch.frag writes.
OUTPUT_COLOR, OUTPUT_DEPTH, OUTPUT_NORMAL, OUTPUT_UV, OUTPUT_LINEAR, OUTPUT_LIGHT, OUTPUT_CURVATURE = 0, 1, 2, 3, 4, 5, 6
#: What a pass of shaders/curves.frag writes.
CURVES_OUTPUT_COLOR, CURVES_OUTPUT_DATA = 0, 1
#: What a pass of shaders/section.frag draws.
MODE_PLANE, MODE_CUT, MODE_DATA = 0, 1, 2


def _name(text: str) -> str:
    return text.upper().replace("-", "_")


def glsl_ids() -> dict[str, int]:
    """The ``#define`` names and values of every shared id."""
    ids: dict[str, int] = {}
    ids.update({f"SURFACE_{_name(name)}": surface.shader_id for name, surface in SURFACES.items()})
    ids.update({f"TRACER_{_name(name)}": value for name, value in TRACERS.items()})
    ids["TRACER_FLOOR"] = FLOOR_TRACER
    ids.update({f"CURVE_{_name(name)}": value for name, value in KINDS.items()})
    ids["MAX_CURVES"] = MAX_CURVES
    ids.update({f"TEXTURE_{_name(name)}": index for index, name in enumerate(TEXTURE_MODES)})
    ids.update({f"TEXTURE_{_name(name)}": index for index, name in enumerate(TEXTURE_KINDS)})
    ids.update(OUTPUT_COLOR=OUTPUT_COLOR, OUTPUT_DEPTH=OUTPUT_DEPTH, OUTPUT_NORMAL=OUTPUT_NORMAL,
               OUTPUT_UV=OUTPUT_UV, OUTPUT_LINEAR=OUTPUT_LINEAR, OUTPUT_LIGHT=OUTPUT_LIGHT,
               OUTPUT_CURVATURE=OUTPUT_CURVATURE)
    ids["SURFACE_NODAL"] = NODAL_SHADER_ID
    ids.update({f"COLOR_BY_{_name(name)}": index for index, name in enumerate(COLOR_BY)})
    ids.update({f"COLORMAP_{_name(name)}": index for index, name in enumerate(COLORMAPS)})
    ids.update(CURVES_OUTPUT_COLOR=CURVES_OUTPUT_COLOR, CURVES_OUTPUT_DATA=CURVES_OUTPUT_DATA)
    ids.update(MODE_PLANE=MODE_PLANE, MODE_CUT=MODE_CUT, MODE_DATA=MODE_DATA)
    return ids
