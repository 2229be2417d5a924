"""Deprecated alias of :mod:`mobman_pin.dynamics.description` (kept for one release)."""

from ._deprecated import alias

alias(__name__)
