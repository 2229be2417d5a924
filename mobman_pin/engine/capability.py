"""What the compiled engine can run: the one list of its reasons, asked once per run.

The compiled engine (:mod:`.loop`) runs any robot (the paper robot on its closed
forms, every other robot and every other task list on the tree kernels) with any
task list (frame positions and orientations, the base point), whole-body or
paper or inertial repulsion, the detour or no escape, and link and obstacle shapes that its
distance kernels hold (:mod:`mobman_pin.geometry.gjk`).
Everything else runs on the reference engine (:mod:`mobman_pin.sim`).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..control.controller import PotentialFieldController
from ..control.modes import Escape
from ..dynamics.model import MobileManipulator
from ..jit import COMPILED, INSTALL_HINT


def law_unsupported(robot: MobileManipulator, repulsion: str, escape: str) -> str | None:
    """Why the compiled engine cannot run this law on ``robot`` (None: it can).

    Any task list runs (positions, orientations, the base point), toward a goal configuration's outputs or a
    goal output of its own (``X_goal``).
    """
    if escape == Escape.CIRCULATION:
        return "the compiled engine has the detour and no escape (pass --escape detour or none)"
    return None


def unsupported(controller: PotentialFieldController) -> str | None:
    """Why the compiled engine cannot run ``controller`` (None: it can): numba, the law, then the shapes."""
    if not COMPILED:
        return INSTALL_HINT
    why = law_unsupported(controller.robot, controller.repulsion_mode, controller.escape)
    if why is None and controller.obstacles:
        why = controller.proximity.compiled_unsupported()
    return why


def is_cached() -> bool:
    """Whether numba's disk cache holds the compiled loop already (the first run after an install compiles it)."""
    here = Path(__file__).resolve().parent
    user = os.environ.get("NUMBA_CACHE_DIR")  # numba then keeps the cache in <dir>/<folder name>_<hash of its path>/
    if user:
        return any(Path(user).glob(f"{here.name}_*/loop.run_chunk-*.nbi"))
    return any((here / "__pycache__").glob("loop.run_chunk-*.nbi"))


__all__ = ["is_cached", "law_unsupported", "unsupported"]
