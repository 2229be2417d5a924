"""Deprecated alias of :mod:`mobman_pin.engine.loop` (kept for one release)."""

from ._deprecated import alias

alias(__name__)
