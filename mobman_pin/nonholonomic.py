"""Deprecated alias of :mod:`mobman_pin.dynamics.nonholonomic` (kept for one release)."""

from ._deprecated import alias

alias(__name__)
