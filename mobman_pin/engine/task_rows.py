"""Each task kind's rows on the tree, compiled once per kind and dispatched by the kind's code (the task registry's).

A kind's tree kernel is a plain numba-compatible function ``rows(T, W, joint, R, t, ws) -> n``: from the tree
pass ``W`` and the frame's world placement (R (3, 3), t (3,) [m]; ``joint`` the joint it moves with), it writes the
kind's n rows of X into ``ws.w``, of J into ``ws.Jp`` and of Jdot v into ``ws.dp`` (n <= 3), using
:mod:`mobman_pin.engine.rigid`'s point and angular terms. The three built-in kinds' are here; a kind registered
with :func:`mobman_pin.control.tasks.register_task` brings its own (``tree_rows``).

:func:`compiled_task_rows` compiles every registered kind's kernel for the tree's types (numba caches each on
disk) and returns them as one tuple of first-class functions, which :func:`mobman_pin.engine.terms.state_into`
calls as ``kernels[kind - 3](...)`` for a registered kind (the built-in kinds by an ``if`` chain): 3 ns a call
against 0.6 (a spike, numba 0.68). A task list of built-in kinds passes None instead of the tuple, and the
loop compiles without it: with the tuple passed, even unused, the paper run took 3.66 us a step against 3.28.
"""

from __future__ import annotations

from ..control.tasks import task_kinds
from ..exceptions import InputError
from ..jit import COMPILED, leaf
from ..numerics import so3
from . import rigid


@leaf
def position_rows(T, W, joint, R, t, ws):
    """A frame's origin, world (3 rows) [m]."""
    rigid.point_terms_into(T, W, joint, (t[0], t[1], t[2]), ws.Jp, ws.dp)
    for r in range(3):
        ws.w[r] = t[r]
    return 3


@leaf
def base_rows(T, W, joint, R, t, ws):
    """The look-ahead point's x, y (2 rows) [m] (its frame is the base point's): the point's first two rows."""
    position_rows(T, W, joint, R, t, ws)
    return 2


@leaf
def orientation_rows(T, W, joint, R, t, ws):
    """A frame's rotation vector log(R) [rad] (3 rows), the world angular velocity its rate."""
    rigid.angular_terms_into(T, W, joint, ws.Jp, ws.dp)
    so3.log_into(R, ws.w)
    return 3


#: the built-in kinds' tree kernels
BUILT_IN = {"position": position_rows, "orientation": orientation_rows, "base": base_rows}

_COMPILED: dict[tuple, object] = {}


def no_rows(T, W, joint, R, t, ws):
    """The slot of a registered kind that brings no tree kernel (never called: such a task refuses the loop)."""
    return 0


def compiled_task_rows(T, ws, used: tuple[str, ...] = ()) -> tuple | None:
    """The registered (not built-in) task kinds' tree kernels, in code order, compiled for tree ``T``'s and ``ws``'s types.

    None when ``used`` (the kinds of the run's task list) are built-in kinds only: the loop then compiles without
    the dispatch. Without numba: the plain functions (the compiled loop does not run then).

    Raises:
        InputError: a used kind that brings no tree kernel (the Pinocchio engine runs it).
    """
    if all(kind in BUILT_IN for kind in used):
        return None
    kernels = []
    for spec in task_kinds():
        if spec.kind in BUILT_IN:
            continue
        if spec.tree_rows is None and spec.kind in used:
            raise InputError(f"task kind {spec.kind!r} has no rows on the tree (register_task(..., tree_rows=)); use engine='pinocchio'")
        kernels.append(no_rows if spec.tree_rows is None else spec.tree_rows)
    if not COMPILED:
        return tuple(kernels)
    import numba
    from numba import types

    sig = types.int64(numba.typeof(T), numba.typeof(ws.tree), types.int64, numba.typeof(ws.R), numba.typeof(ws.t), numba.typeof(ws))
    out = []
    for fn in kernels:
        key = (fn, sig)
        if key not in _COMPILED:
            _COMPILED[key] = numba.njit(sig, cache=True, error_model="numpy", _nrt=False)(fn)  # type: ignore[call-overload]  # _nrt: numba's private option
        out.append(_COMPILED[key])
    return tuple(out)


__all__ = ["BUILT_IN", "base_rows", "compiled_task_rows", "no_rows", "orientation_rows", "position_rows"]
