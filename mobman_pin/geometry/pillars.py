"""A cylinder beside an upright cylinder (a pillar): the closed form of the side-wall case.

GJK converges only linearly between two curved shapes (about nine iterations
per call to the 1e-11 tolerance, even warm-started), and a link against a
pillar is the commonest pair of a run. Most of the time the closest point of
the pillar is on its side wall, and then the distance is a planar problem.

For a pillar P (axis (cx, cy), radius rho, heights [z0, z1]) and any point a,
dist(a, P) >= rho(a) - rho, where rho(a) is a's horizontal distance from the
axis, with equality when a's height is within [z0, z1]. So for a link C,

    dist(C, P) >= d_xy(c, proj C) - rho,

and the bound is the distance when a point of C that attains d_xy lies within
the pillar's heights (checked; otherwise the caller falls back to GJK). The
projection of a cylinder (centre m, unit axis u, half height h, radius r)
onto the plane is a stadium with elliptic ends: the segment of half length
h |u_xy| along e_s = u_xy / |u_xy| plus the ellipse of the end disks, semi
axes r |u_z| along e_s and r along e_n (horizontal, normal to e_s). In the
(s, n) frame the distance from the axis point is either a flat side's
(|n| - r, when |s| is within the segment) or a point-to-ellipse distance
(Newton on Eberly's secular function, which converges monotonically from
below; D. Eberly, *Distance from a point to an ellipse*, 2013).

A horizontal link (a wheel: u_z = 0) has degenerate end ellipses, segments
along e_n: a flat end face facing the pillar has a vertical chord of closest
points. As :mod:`.prisms` does for overlapping heights, the middle of the
chord's part within the pillar's heights is taken.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import leaf
from .gjk import CYLINDER
from .prisms import DISK, as_prism

#: links this close to vertical (|u_xy| below it) are left to the prisms' closed form or GJK
NEAR_VERTICAL = 1e-9
NEWTON_ITERATIONS = 60


def _ellipse_closest(e0: float, e1: float, y0: float, y1: float) -> tuple[float, float]:
    """The point (x0, x1) of the ellipse (x0/e0)^2 + (x1/e1)^2 = 1 nearest to (y0, y1), all >= 0, (y0, y1) outside it.

    e0 > 0, e1 > 0. Eberly's root t > 0 of F(t) = (e0 y0 / (t + e0^2))^2 + (e1 y1 / (t + e1^2))^2 - 1:
    F is convex and decreasing, so Newton from a point below the root rises to it monotonically; the
    start max(e0 y0 - e0^2, e1 y1 - e1^2, 0) is below the root (there one term alone is >= 1).
    """
    if y1 == 0.0:  # outside, on an axis: the vertex
        return e0, 0.0
    if y0 == 0.0:
        return 0.0, e1
    a0, a1 = e0 * y0, e1 * y1
    s0, s1 = e0 * e0, e1 * e1
    t = max(a0 - s0, a1 - s1, 0.0)
    for _ in range(NEWTON_ITERATIONS):
        r0, r1 = a0 / (t + s0), a1 / (t + s1)
        f = r0 * r0 + r1 * r1 - 1.0
        if f <= 0.0:
            break
        df = 2.0 * (r0 * r0 / (t + s0) + r1 * r1 / (t + s1))
        step = f / df
        if not t + step > t:
            break  # no change left in floating point
        t += step
    return s0 * y0 / (t + s0), s1 * y1 / (t + s1)


ellipse_closest = leaf(_ellipse_closest)


def _cylinder_pillar(
    kind_a: int, size_a: np.ndarray, R_a: np.ndarray, t_a: np.ndarray,
    kind_b: int, size_b: np.ndarray, R_b: np.ndarray, t_b: np.ndarray,
    pa: np.ndarray, pb: np.ndarray, prism: np.ndarray,
) -> float:  # fmt: skip
    """The distance [m] from cylinder a to the upright cylinder b (closest points into pa, pb), or -1.

    -1: not that pair, a nearly vertical link (:data:`NEAR_VERTICAL`), projections that reach the
    pillar's disk (touching, overlapping, or apart in height only), or a closest point outside the
    pillar's heights: the caller's GJK decides those. ``prism``: scratch (9,).
    """
    if kind_a != CYLINDER or not as_prism(kind_b, size_b, R_b, t_b, prism) or prism[0] != DISK:
        return -1.0
    cx, cy, rho, z0, z1 = prism[1], prism[2], prism[3], prism[7], prism[8]
    r, h = size_a[0], size_a[1]
    ux, uy, uz = R_a[0, 2], R_a[1, 2], R_a[2, 2]
    sig = math.sqrt(ux * ux + uy * uy)
    if sig < NEAR_VERTICAL:
        return -1.0
    sx, sy = ux / sig, uy / sig  # e_s
    nx, ny = -sy, sx  # e_n
    ox, oy = cx - t_a[0], cy - t_a[1]
    cs, cn = sx * ox + sy * oy, nx * ox + ny * oy
    half = h * sig
    sgn_n = 1.0 if cn >= 0.0 else -1.0
    if abs(cs) <= half:
        # a flat side: the rim point on e_n at the axis parameter cs / sig
        dxy = abs(cn) - r
        tau = cs / sig
        ax, ay, az = t_a[0] + tau * ux + sgn_n * r * nx, t_a[1] + tau * uy + sgn_n * r * ny, t_a[2] + tau * uz
    else:
        side = 1.0 if cs > 0.0 else -1.0
        y0, y1 = abs(cs) - half, abs(cn)
        ex, ey, ez = t_a[0] + side * h * ux, t_a[1] + side * h * uy, t_a[2] + side * h * uz  # the near end disk's centre
        alpha = r * abs(uz)
        if alpha == 0.0:
            # a vertical end disk: its projection is the segment n in [-r, r]; the closest points, a vertical chord
            x1 = min(y1, r)
            dxy = math.sqrt(y0 * y0 + (y1 - x1) * (y1 - x1))
            half_chord = math.sqrt(max(r * r - x1 * x1, 0.0))
            lo, hi = max(ez - half_chord, z0), min(ez + half_chord, z1)
            if lo > hi:
                return -1.0
            ax, ay, az = ex + sgn_n * x1 * nx, ey + sgn_n * x1 * ny, 0.5 * (lo + hi)
        else:
            if y1 * y1 * alpha * alpha + y0 * y0 * r * r <= alpha * alpha * r * r:
                return -1.0  # the axis point is within the end ellipse: the projections overlap
            x0, x1 = ellipse_closest(alpha, r, y0, y1)
            dxy = math.sqrt((y0 - x0) * (y0 - x0) + (y1 - x1) * (y1 - x1))
            # the disk point projecting to (side x0, sgn_n x1): along w = (|uz| e_s, -sign(uz) sig) and e_n
            k = side * x0 / alpha * r
            wz = -sig if uz > 0.0 else sig
            ax, ay, az = ex + k * abs(uz) * sx + sgn_n * x1 * nx, ey + k * abs(uz) * sy + sgn_n * x1 * ny, ez + k * wz
    d = dxy - rho
    if not d > 0.0 or not z0 <= az <= z1:
        return -1.0
    gx, gy = ax - cx, ay - cy
    g = math.sqrt(gx * gx + gy * gy)
    pa[0], pa[1], pa[2] = ax, ay, az
    pb[0], pb[1], pb[2] = cx + rho * gx / g, cy + rho * gy / g, az
    return d


cylinder_pillar = leaf(_cylinder_pillar)

__all__ = ["NEAR_VERTICAL", "cylinder_pillar", "ellipse_closest"]
