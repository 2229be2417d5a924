"""A shape written as a user would, in one file: an upright prism on a regular polygon (a hexagonal pillar, say).

It touches nothing in the package: its vertices are all it gives; :class:`~mobman_pin.geometry.shapes.Polytope`
makes the rest (coal's convex shape for the Pinocchio engine, the packed hull for the compiled one, the floor
outline for routes, the surface for scans, the drawing). ``tests/test_extension_points.py`` registers it.
"""

from __future__ import annotations

import numpy as np

from mobman_pin.geometry.shapes import Field, Polytope

#: the scenario table of ``kind = "ngon"``: what each field is and the constructor's keyword
SCHEMA = {
    "center": Field("vector3"),
    "radius": Field("positive"),
    "height": Field("positive"),
    "sides": Field("integer", required=False, default=6),
    "yaw_deg": Field("degrees", required=False, default=0.0, argument="yaw"),
}


class Ngon(Polytope):
    """An upright prism: a regular ``sides``-gon of circumradius ``radius`` [m], ``height`` [m] tall, at ``center``."""

    def __init__(self, *, center: object, radius: float, height: float, sides: int = 6, yaw: float = 0.0, name: str = "") -> None:
        a = 2 * np.pi * np.arange(sides) / sides
        ring = np.column_stack([radius * np.cos(a), radius * np.sin(a)])
        vertices = np.vstack([np.column_stack([ring, np.full(sides, z)]) for z in (-height / 2, height / 2)])
        super().__init__(vertices, center=center, yaw=yaw, name=name)
        self.radius, self.height, self.sides = radius, height, sides
