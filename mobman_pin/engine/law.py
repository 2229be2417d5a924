"""Deprecated alias of :mod:`mobman_pin.control.law` (kept for one release)."""

from .._deprecated import alias

alias(__name__)
