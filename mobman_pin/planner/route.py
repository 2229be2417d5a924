"""The global guide's route: a shortest collision-free path for a point of the base, through the known obstacles.

The base's look-ahead point L (the base task's point) is planned as a disc in
the floor plane. Each known obstacle becomes its footprint: the convex hull of
what the robot knows of it (a scan's seen points, or the whole surface),
projected on the floor. The footprints, inflated by the disc's radius, are
the forbidden set; the route is the shortest path outside it, on the
visibility graph of the inflated set's vertices (Lozano-Pérez & Wesley 1979:
for a point among polygons the shortest path bends only at their vertices).

Why a visibility graph and not OMPL's sampling planners: in the plane, for a
point among polygons, it is *exact* (the shortest path, found every time),
*complete* (it fails only when no path exists, and then the free space's
connected components prove it) and *deterministic* (the same scene gives the
same route on any machine, as the sweep's rows require). RRT* or PRM* are
probabilistically complete, anytime (their answer depends on the time given),
and a failure of theirs is no evidence.

The route is tried in tiers (:data:`TIERS`), most cautious first:

1. every obstacle, the disc about L that holds the base plus a margin for the arm;
2. every obstacle, the disc alone;
3. only the obstacles that reach below the base's top (the arm passes over or
   under the rest: its repulsion handles them), the same disc;
4. those obstacles, and the disc inscribed in the base about P, for P itself.

Where the robot stands (or is asked to stand) is free even when the disc there
would touch a footprint: a route may leave the start, and reach the goal,
straight away from the nearest footprint within the end's own clearance.

When even tier 4 finds no way, the scene is **unreachable**: the footprints of
the obstacles at the base's height, inflated by the largest disc about P that
lies within the base's footprint, separate the start from the goal. Every base
configuration covers that disc, so no collision-free motion of the base
exists. :class:`Unreachable` holds the evidence: the free space's component of
each end and the obstacles that bound the start's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from ..exceptions import ScenarioError
from ..geometry.footprint import BaseExtent
from ..geometry.obstacles import Obstacle

#: the tiers of :func:`plan_route`, most cautious first
TIERS = ("all obstacles, the base's disc about L plus the margin", "all obstacles, the base's disc about L",
         "obstacles at the base's height, the base's disc about L", "obstacles at the base's height, the disc inscribed in the base about P")  # fmt: skip

_QUAD_SEGS = 4  # the inflation's arcs as 4 chords per quarter circle (shapely's buffer)
_GRAZE = 1e-4  # visibility is checked against the set inflated this much less [m], so that edges may run along it
#: the most corners the visibility graph may have: it checks every pair (10 000 corners are 5e7 segments,
#: about a minute and 2 GB); a scene with more is refused, naming its count, rather than running out of memory
MAX_CORNERS = 10_000


class Footprint(NamedTuple):
    """What the guide knows of one obstacle in the floor plane."""

    obstacle: int  #: the obstacle's index in the scene
    name: str
    outline: np.ndarray  #: (k, 2) the convex outline, counter-clockwise [m], world
    z_min: float  #: the lowest known point [m]


class Route(NamedTuple):
    """A route for the base point: waypoints from start to goal, and how it was found."""

    points: np.ndarray  #: (n, 2) waypoints [m], world; the first is the start, the last the goal
    length: float  #: [m]
    tier: int  #: 1, 2 or 3 (:data:`TIERS`)
    radius: float  #: the disc's radius it keeps clear of the footprints [m]

    def as_path(self) -> np.ndarray:
        """(n, 3): x, y and the arc length s at each waypoint [m] (what the carrot kernel reads)."""
        seg = np.hypot(*np.diff(self.points, axis=0).T)
        return np.column_stack([self.points, np.concatenate([[0.0], np.cumsum(seg)])])


class Unreachable(NamedTuple):
    """The evidence that no way exists: the start and the goal lie in different components of the free space."""

    reason: str
    radius: float  #: the inscribed disc's radius [m]
    blocking: tuple[str, ...]  #: the obstacles whose footprints bound the start's component
    start_area: float  #: the start's free component's area [m^2] (inf: it reaches the open floor)
    goal_area: float  #: the goal's [m^2] (0: the goal itself is inside the inflated footprints)


def footprints(obstacles: Sequence[Obstacle], resolution: float = 0.05) -> list[Footprint]:
    """Each obstacle's known footprint (:meth:`~mobman_pin.geometry.obstacles.Obstacle.floor_outline`): of a scan, its seen points."""
    out = []
    for i, o in enumerate(obstacles):
        outline = o.floor_outline(resolution)
        out.append(Footprint(i, o.name or f"obstacles[{i}]", outline.points, outline.bottom))
    return out


def _inflated(prints: Sequence[Footprint], radius: float):
    import shapely

    shapes = [shapely.MultiPoint(p.outline).convex_hull.buffer(radius, quad_segs=_QUAD_SEGS) for p in prints]
    return shapely.union_all(shapes) if shapes else shapely.Polygon()


def shortest_path(start: np.ndarray, goal: np.ndarray, prints: Sequence[Footprint], radius: float) -> np.ndarray | None:
    """The shortest path (n, 2) from start to goal that keeps a disc of ``radius`` off ``prints``; None: there is none.

    An end within ``radius`` of a footprint may leave it (or be reached) straight away from the nearest
    footprint, in its own clearance: that swept disc is taken out of the forbidden set. None also when an
    end lies on a footprint.

    Raises:
        ScenarioError: a visibility graph of more than :data:`MAX_CORNERS` corners.
    """
    import shapely
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    blocked = _inflated(prints, radius - _GRAZE)
    if blocked.is_empty:
        return np.array([start, goal])
    outer = _inflated(prints, radius)
    raw = _inflated(prints, 0.0)
    for end in (start, goal):
        p = shapely.Point(end)
        if blocked.intersects(p):
            room = float(raw.distance(p))
            if room <= 2.0 * _GRAZE:
                return None
            near = np.asarray(shapely.shortest_line(raw, p).coords)[0]
            away = (end - near) / room  # straight away from the nearest footprint, the disc of the end's clearance swept
            way = shapely.LineString([end, end + away * (radius - room + 10.0 * _GRAZE)])
            blocked = blocked.difference(way.buffer(room - _GRAZE, quad_segs=_QUAD_SEGS))
            outer = outer.difference(way.buffer(room - 2.0 * _GRAZE, quad_segs=_QUAD_SEGS))
    if outer.is_empty:
        return np.array([start, goal])
    rings = [outer] if outer.geom_type == "Polygon" else list(outer.geoms)
    corners = [np.asarray(r.exterior.coords)[:-1] for r in rings] + [np.asarray(h.coords)[:-1] for r in rings for h in r.interiors]
    nodes = np.vstack([start[None], goal[None], *corners])
    n = len(nodes)
    if n > MAX_CORNERS:
        raise ScenarioError(
            f"the route planner's visibility graph would have {n} corners ({len(prints)} obstacle footprints), more than the "
            f"{MAX_CORNERS} it checks pair by pair: merge small obstacles into fewer shapes, or use planner = 'field'"
        )
    i, j = np.triu_indices(n, k=1)
    lines = shapely.linestrings(np.stack([nodes[i], nodes[j]], axis=1))
    shapely.prepare(blocked)
    free = ~shapely.intersects(blocked, lines)
    w = np.hypot(*(nodes[i] - nodes[j]).T)[free]
    graph = csr_matrix((w, (i[free], j[free])), shape=(n, n))
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not math.isfinite(dist[1]):
        return None
    path, k = [1], 1
    while k != 0:
        k = int(pred[k])
        path.append(k)
    return nodes[path[::-1]]


def _distance(p: Footprint, point) -> float:
    """The distance [m] from a floor point (shapely) to a footprint's outline (a polygon, or a segment if flat)."""
    import shapely

    shape = shapely.Polygon(p.outline) if len(p.outline) > 2 else shapely.LineString(p.outline)
    return float(shape.distance(point))


def separation(start: np.ndarray, goal: np.ndarray, prints: Sequence[Footprint], radius: float) -> Unreachable | None:
    """The evidence that ``prints`` inflated by ``radius`` separate start from goal (None: they do not)."""
    import shapely

    blocked = _inflated(prints, radius)
    ps, pg = shapely.Point(start), shapely.Point(goal)
    names = [p.name for p in prints]
    if blocked.is_empty:
        return None
    lo = np.minimum(np.min(np.vstack([p.outline for p in prints]), axis=0), np.minimum(start, goal)) - 2.0 * radius - 1.0
    hi = np.maximum(np.max(np.vstack([p.outline for p in prints]), axis=0), np.maximum(start, goal)) + 2.0 * radius + 1.0
    frame = shapely.box(lo[0], lo[1], hi[0], hi[1])
    free = frame.difference(blocked)
    parts = [free] if free.geom_type == "Polygon" else list(free.geoms)

    def component(point):
        for part in parts:
            if part.covers(point):
                return part
        return None

    cs, cg = component(ps), component(pg)
    if cs is not None and cs is cg:
        return None
    open_floor = frame.exterior

    def area(part) -> float:
        return 0.0 if part is None else (math.inf if part.intersects(open_floor) else float(part.area))

    def too_close(which: str, point) -> tuple[list[str], str]:
        hits = sorted((_distance(p, point), p.name) for p in prints if _inflated([p], radius).covers(point))
        named = ", ".join(f"{n!r} ({d:.3f} m)" for d, n in hits) or "an obstacle"
        why = f"the {which}'s base is closer than the base's inscribed radius {radius:.3f} m to the footprint of {named}"
        return [n for _, n in hits], why

    if cg is None:
        near, reason = too_close("goal", pg)
    elif cs is None:
        near, reason = too_close("start", ps)
    else:
        # the obstacles that enclose: those bounding the component that does not reach the open floor (the start's if
        # both are closed), not every obstacle that borders the open floor
        closed = cs if area(cs) < math.inf or area(cg) == math.inf else cg
        near = [names[k] for k, p in enumerate(prints) if _inflated([p], radius).buffer(1e-6).intersects(closed.boundary)]
        reason = (f"the footprints of {', '.join(near) or 'the obstacles'}, inflated by the base's inscribed radius "
                  f"{radius:.3f} m, separate the start from the goal")  # fmt: skip
    return Unreachable(reason, radius, tuple(near), area(cs), area(cg))


def plan_route(start_q: np.ndarray, goal_q: np.ndarray, obstacles: Sequence[Obstacle], base: BaseExtent, margin: float) -> Route | Unreachable:
    """The route of the base point L from configuration start_q to goal_q (nq,), tier by tier (:data:`TIERS`)."""
    prints = footprints(obstacles)
    low = [p for p in prints if p.z_min < base.top]

    def point(q: np.ndarray, ahead: float) -> np.ndarray:
        return np.array([q[0] + ahead * math.cos(q[2]), q[1] + ahead * math.sin(q[2])])

    tiers = ((prints, base.radius_L + margin, base.look_ahead), (prints, base.radius_L, base.look_ahead), (low, base.radius_L, base.look_ahead),
             (low, base.inscribed_P, 0.0))  # fmt: skip
    for k, (which, radius, ahead) in enumerate(tiers, start=1):
        a, b = point(start_q, ahead), point(goal_q, ahead)
        path = shortest_path(a, b, which, radius)
        if path is not None:
            if ahead == 0.0:  # tier 4 plans P; the carrot drives L: L's own ends, the bends kept
                path = np.vstack([point(start_q, base.look_ahead), path[1:-1], point(goal_q, base.look_ahead)])
            return Route(path, float(np.sum(np.hypot(*np.diff(path, axis=0).T))), k, radius)
    evidence = separation(point(start_q, 0.0), point(goal_q, 0.0), low, base.inscribed_P)
    if evidence is None:  # the visibility graph is complete: this cannot be; say so rather than guess
        return Unreachable("no route was found although the free space connects start and goal (a bug: please report it)",
                           base.inscribed_P, (), math.nan, math.nan)  # fmt: skip
    return evidence


__all__ = ["TIERS", "Footprint", "Route", "Unreachable", "footprints", "plan_route", "separation", "shortest_path"]
