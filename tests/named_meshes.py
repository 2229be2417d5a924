"""The named robots' mesh links, for the hull and pieces tests (``tests/`` is on the path, as for gjk_pairs)."""

from __future__ import annotations

import warnings
from collections.abc import Iterator

from mobman_pin.dynamics import robots
from mobman_pin.geometry import pieces

NAMES = ("tiago", "stretch", "albert")


def named_robots() -> Iterator[tuple[str, object]]:
    """(name, robot) for TIAGo, Stretch and Albert, loaded with their URDF warnings silenced."""
    for name in NAMES:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield name, robots.load(name)


def mesh_links(robot) -> Iterator[tuple[object, tuple]]:
    """(geometry object, (vertices (k, 3), triangles (t, 3))) of each of ``robot``'s mesh collision geometries."""
    for g in robot.collision_model.geometryObjects:
        mesh = pieces.mesh_triangles(g.geometry)
        if mesh is not None:
            yield g, mesh
