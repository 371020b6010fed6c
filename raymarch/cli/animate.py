"""Temporary: delegates to the application module until it is split."""

from ..animate.animation import register_command

__all__ = ["register_command"]
