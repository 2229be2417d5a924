"""Old module paths, kept for one release as aliases of their new homes (see ``docs/design.md``, layout)."""

from __future__ import annotations

import importlib
import sys
import warnings
from types import ModuleType

#: old module path -> its new home
MOVED = {
    "mobman_pin.params": "mobman_pin.dynamics.params",
    "mobman_pin.description": "mobman_pin.dynamics.description",
    "mobman_pin.urdf_tools": "mobman_pin.dynamics.urdf",
    "mobman_pin.model": "mobman_pin.dynamics.model",
    "mobman_pin.nonholonomic": "mobman_pin.dynamics.nonholonomic",
    "mobman_pin.kernels": "mobman_pin.dynamics.kernels",
    "mobman_pin.robots": "mobman_pin.dynamics.robots",
    "mobman_pin._mujoco": "mobman_pin.dynamics.mujoco",
    "mobman_pin.planning.obstacles": "mobman_pin.geometry.obstacles",
    "mobman_pin.planning.proximity": "mobman_pin.geometry.proximity",
    "mobman_pin.planning.gjk": "mobman_pin.geometry.gjk",
    "mobman_pin.planning.pairs": "mobman_pin.geometry.pairs",
    "mobman_pin.planning.prisms": "mobman_pin.geometry.prisms",
    "mobman_pin.planning.pillars": "mobman_pin.geometry.pillars",
    "mobman_pin.planning.facets": "mobman_pin.geometry.facets",
    "mobman_pin.planning.tree": "mobman_pin.engine.tree",
    "mobman_pin.planning.control": "mobman_pin.control.controller",
    "mobman_pin.planning.tasks": "mobman_pin.control.tasks",
    "mobman_pin.planning.limits": "mobman_pin.control.limits",
    "mobman_pin.planning.escape": "mobman_pin.control.escape",
    "mobman_pin.planning.potentials": "mobman_pin.control.potentials",
    "mobman_pin.compiled_law": "mobman_pin.control.law",
    "mobman_pin.engine.law": "mobman_pin.control.law",
    "mobman_pin.fast": "mobman_pin.engine.closed_forms",
    "mobman_pin.loop": "mobman_pin.engine.loop",
    "mobman_pin.simulation": "mobman_pin.sim",
}


def alias(old: str) -> ModuleType:
    """Warn that ``old`` moved, and make ``import old`` give the new module itself."""
    new = MOVED[old]
    warnings.warn(f"{old} is deprecated; import {new} instead (the old path goes in the next release)", DeprecationWarning,
                  stacklevel=3)  # fmt: skip
    module = importlib.import_module(new)
    sys.modules[old] = module
    return module
