"""Deprecated alias of :mod:`mobman_pin.dynamics.mujoco` (kept for one release)."""

from ._deprecated import alias

alias(__name__)
