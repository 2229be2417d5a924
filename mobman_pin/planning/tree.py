"""Deprecated alias of :mod:`mobman_pin.engine.tree` (kept for one release)."""

from .._deprecated import alias

alias(__name__)
