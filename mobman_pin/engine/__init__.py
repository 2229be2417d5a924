"""The compiled engine: the whole run with obstacles in one numba loop.

* :mod:`.capability`: what it can run (:func:`unsupported`, the one list of reasons), light to import.
* :mod:`.tree`: the robot as arrays (joint placements, point forces through S).
* :mod:`.closed_forms`: the paper robot's generated reduced dynamics and kinematics, and RK4.
* :mod:`.law`: the torque law's compiled parts; :mod:`.loop`: the loop itself, :func:`simulate_compiled`
  and :func:`simulate_batch`.

The loop's names load numba on first use (it is an optional dependency: ``pip install 'mobman-pin[fast]'``).
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from .capability import law_unsupported, unsupported

_LAZY = {"BatchResult": "loop", "Packed": "loop", "pack": "loop", "simulate_batch": "loop", "simulate_compiled": "loop"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["BatchResult", "Packed", "law_unsupported", "pack", "simulate_batch", "simulate_compiled", "unsupported"]
