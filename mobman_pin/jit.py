"""The one compile switch: numba when it is installed, the plain Python function otherwise.

Every compiled kernel of the package is decorated here, so that the compiled
engine and the Python path run the same source:

* :data:`jit`: compiled with numba (cached on disk); the function itself without numba.
* :data:`leaf`: as :data:`jit`, for kernels that allocate nothing (numba refuses to compile one
  that does), compiled without reference counting. The caller owns every array. Why this
  matters is in ``docs/design.md`` (reference counts on the hot paths).
* :data:`inline_leaf`: as :data:`leaf`, inlined into each caller by numba (its IR, before LLVM): for the small
  kernels inside other kernels' loops, where a call's cost shows (the Cholesky factor and forward substitution).
* :data:`parallel`: as :data:`jit`, with numba's ``parallel=True`` for batches over :data:`prange`.
* :data:`threaded`: as :data:`jit`, releasing the GIL (numba's ``nogil=True``), for a batch whose rows Python
  threads run side by side (:func:`thread_count` of them): numba's parallel functions take no tuple that holds
  tuples, and the engine's law does.
* :data:`literally`: numba's, to compile a kernel for a constant size (its loops unrolled); the identity without numba.
* :func:`require_numba`: raise :class:`~mobman_pin.DependencyError` with the install hint
  where a code path needs the compiler, not just the Python fallback.

Every kernel is compiled with numba's ``error_model="numpy"``: a float division by zero gives IEEE's inf or NaN,
which the stop rules catch (:mod:`mobman_pin.sim.stop`), instead of a test of the divisor before every division
to raise Python's ZeroDivisionError. That test cost the paper run 0.15 us a step, and the run is the same to the bit.
"""

from __future__ import annotations

import warnings as _warnings

from .exceptions import DependencyError

try:  # numba is optional: without it the same functions run as Python
    import numba as _nb

    jit = _nb.njit(cache=True, error_model="numpy")
    leaf = _nb.njit(cache=True, error_model="numpy", _nrt=False)  # type: ignore[call-overload]  # numba's private option, not in its stubs
    inline_leaf = _nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")  # type: ignore[call-overload]
    parallel = _nb.njit(cache=True, error_model="numpy", parallel=True)
    threaded = _nb.njit(cache=True, error_model="numpy", nogil=True)
    prange = _nb.prange
    literally = _nb.literally
    COMPILED = True
    # the task kinds' tree kernels are first-class functions (engine/task_rows.py): numba says so at each compile
    _warnings.filterwarnings("ignore", message=".*First-class function type feature is experimental", category=_nb.NumbaExperimentalFeatureWarning)
except ImportError:  # pragma: no cover

    def jit(f):  # noqa: D103
        return f

    leaf = inline_leaf = parallel = threaded = jit
    prange = range  # type: ignore[misc]

    def literally(x):  # noqa: D103
        return x
    COMPILED = False

INSTALL_HINT = "the compiled engine needs numba: pip install 'mobman-pin[fast]' (or pip install numba)"


def thread_count() -> int:
    """How many threads a batch runs on: numba's thread count (NUMBA_NUM_THREADS; every core by default), 1 without numba."""
    return int(_nb.get_num_threads()) if COMPILED else 1


def require_numba() -> None:
    """Raise DependencyError (with the install hint) if numba is not installed."""
    if not COMPILED:
        raise DependencyError(INSTALL_HINT)


__all__ = ["COMPILED", "INSTALL_HINT", "inline_leaf", "jit", "leaf", "literally", "parallel", "prange", "require_numba", "thread_count", "threaded"]
