"""Deprecated alias of :mod:`mobman_pin.dynamics.robots` (kept for one release)."""

from ._deprecated import alias

alias(__name__)
