"""The section plane's keys (X cycles orientations, ``[`` and ``]`` move the plane), as a part of
:class:`~raymarch.window.controller.Controller`: the state they read and the actions they run."""

from __future__ import annotations

import math

from ..model.camera import Camera
from ..model.curves import Curve
from ..model.planes import Plane, matching_curve
from ..model.scene import Scene
from . import keys
from .hud import section_lines
from .settings import SECTION_ORIENTATIONS, describe_plane, orientation_of, section_limit, section_plane, step_section


class SectionKeys:
    """The section plane of the window: None (off) or a Plane, and its place in the cycle of the
    section key (``section_choice``: an orientation's label, "start" for the plane the window
    started with, or None)."""

    scene: Scene
    camera: Camera
    initial_section: Plane | None
    section: Plane | None
    section_choice: str | None

    def say(self, text: str) -> None:  # the controller's
        """Show ``text`` in the overlay."""
        raise NotImplementedError

    def _touch(self) -> None:  # the controller's
        raise NotImplementedError

    def _section_cycle(self) -> list[str | None]:
        cycle: list[str | None] = [None, *(label for label, _ in SECTION_ORIENTATIONS)]
        if self.initial_section is not None and orientation_of(self.initial_section) is None:
            cycle.append("start")
        return cycle

    def _set_section_plane(self, plane: Plane | None) -> None:
        """Show ``plane`` (None: no section), placing it in the section key's cycle."""
        choice = None if plane is None else (orientation_of(plane) or "start")
        if plane != self.section or choice != self.section_choice:
            self.section, self.section_choice = plane, choice
            self._touch()

    @property
    def section_match(self) -> Curve | None:
        """The paper's plane curve that the section is (:func:`raymarch.model.planes.matching_curve`), or None."""
        return None if self.section is None else matching_curve(self.scene, self.section)

    def section_text(self) -> list[str]:
        """Overlay lines about the section plane (none while it is off)."""
        return section_lines(self.scene, self.section, self.section_match)

    def action_cycle_section(self, key: int, mods: int) -> None:
        """Show the section plane's next orientation, or none (shift: the previous one)."""
        cycle = self._section_cycle()
        index = cycle.index(self.section_choice) if self.section_choice in cycle else 0
        choice = cycle[(index + (-1 if mods & keys.MOD_SHIFT else 1)) % len(cycle)]
        if choice is None:
            self._set_section_plane(None)
            self.say("section off")
            return
        offset = self.section.offset if self.section is not None else (
            self.initial_section.offset if self.initial_section is not None else 0.0)
        if choice == "start":
            normal = self.initial_section.normal  # type: ignore[union-attr]
        else:
            normal = dict(SECTION_ORIENTATIONS)[choice]
            if normal is None:  # facing the camera: the normal points back at the eye
                normal = tuple(-self.camera.basis()[0])
        limit = section_limit(self.scene, normal)
        plane = section_plane(normal, min(max(offset, -limit), limit))
        self.section, self.section_choice = plane, choice
        self._touch()
        self.say(f"section: {describe_plane(plane)}")

    def action_section_forward(self, key: int, mods: int) -> None:
        """Move the section plane one step along its normal (shift: a fine step)."""
        self._move_section(+1, bool(mods & keys.MOD_SHIFT))

    def action_section_back(self, key: int, mods: int) -> None:
        """Move the section plane one step back along its normal (shift: a fine step)."""
        self._move_section(-1, bool(mods & keys.MOD_SHIFT))

    def _move_section(self, direction: int, fine: bool) -> None:
        plane = self.section
        if plane is None:
            self.say("no section plane: X shows one")
            return
        offset = step_section(self.scene, plane.offset, plane.normal, direction, fine)
        if offset == plane.offset or math.isclose(offset, plane.offset, rel_tol=0.0, abs_tol=1e-12):
            self.say("the section plane is at the edge of the box")
            return
        self.section = section_plane(plane.normal, offset)
        self._touch()
