"""Deprecated alias of :mod:`mobman_pin.geometry.pillars` (kept for one release)."""

from .._deprecated import alias

alias(__name__)
