"""Deprecated alias of :mod:`mobman_pin.control.escape` (kept for one release)."""

from .._deprecated import alias

alias(__name__)
