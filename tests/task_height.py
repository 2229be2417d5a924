"""A task kind written as a user would, in one file: the height of a frame above the floor (1 row) [m].

Its rows on the Pinocchio engine come from the frame's terms (``FrameTerms``); on the compiled engine from the
tree's point terms (``engine.rigid.point_terms_into``), the same quantities by other code. It touches nothing in
the package: ``tests/test_extension_points.py`` registers it and runs it on both engines.
"""

from __future__ import annotations

from dataclasses import dataclass

from mobman_pin.control.tasks import FrameTerms
from mobman_pin.engine import rigid


@dataclass(frozen=True)
class FrameHeight:
    """The world z of frame ``frame`` (default: the end effector) [m], 1 row."""

    frame: str | None = None
    kp: float | None = None
    kv: float | None = None
    kind = "height"
    dim = 1


def pinocchio_rows(terms: FrameTerms):
    return terms.p[2:3], terms.J_point[2:3], terms.drift_point[2:3]


def tree_rows(T, W, joint, R, t, ws):
    rigid.point_terms_into(T, W, joint, (t[0], t[1], t[2]), ws.Jp, ws.dp)
    ws.w[0] = t[2]
    ws.dp[0] = ws.dp[2]
    for a in range(ws.Jp.shape[1]):
        ws.Jp[0, a] = ws.Jp[2, a]
    return 1
