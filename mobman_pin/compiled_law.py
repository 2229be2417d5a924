"""Deprecated alias of :mod:`mobman_pin.engine.law` (kept for one release)."""

from ._deprecated import alias

alias(__name__)
