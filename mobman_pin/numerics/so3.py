"""Rotations as rotation vectors: exp and log of SO(3), as allocation-free kernels.

The orientation task (:class:`mobman_pin.control.tasks.FrameOrientation`) writes a
frame's rotation R as its rotation vector w = log(R) [rad] (|w| in [0, pi]) and its
error as log(R R_d^T) (world frame). Pinocchio's ``log3`` and ``exp3`` are the
reference on the Python path; these are the same maps for the compiled engine,
held to the true rotation vector at 1e-13 rad and to Pinocchio per query
(``tests/test_so3.py``; at pi itself the sign is open).

* :func:`exp_into`: Rodrigues' formula, w (3,) -> R (3, 3).
* :func:`log_into`: R -> w; near the identity by the series of theta / (2 sin
  theta), near pi from R's symmetric part (the skew part vanishes there).
* :func:`error_into`: log(exp(w) exp(w_d)^T), the orientation task's error.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import leaf

#: below this angle [rad] the series replace theta / sin(theta) (their error is below 1e-16 there)
SMALL = 1e-4
#: within this of pi [rad] the log reads R's symmetric part: the skew part's 2 sin(theta) loses its digits
NEAR_PI = 1e-2


def _exp_into(w0: float, w1: float, w2: float, R: np.ndarray) -> None:
    """R = exp([w]x) (3, 3) for the rotation vector w [rad]."""
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    t = math.sqrt(t2)
    if t < SMALL:  # sin(t)/t and (1 - cos t)/t^2 by their series
        a = 1.0 - t2 / 6.0
        b = 0.5 - t2 / 24.0
    else:
        a = math.sin(t) / t
        b = (1.0 - math.cos(t)) / t2
    R[0, 0] = 1.0 - b * (w1 * w1 + w2 * w2)
    R[1, 1] = 1.0 - b * (w0 * w0 + w2 * w2)
    R[2, 2] = 1.0 - b * (w0 * w0 + w1 * w1)
    R[0, 1], R[1, 0] = b * w0 * w1 - a * w2, b * w0 * w1 + a * w2
    R[0, 2], R[2, 0] = b * w0 * w2 + a * w1, b * w0 * w2 - a * w1
    R[1, 2], R[2, 1] = b * w1 * w2 - a * w0, b * w1 * w2 + a * w0


exp_into = leaf(_exp_into)


def _log_into(R: np.ndarray, w: np.ndarray) -> None:
    """w = log(R) (3,) [rad], |w| <= pi, for a rotation matrix R (3, 3)."""
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)  # cos(t)
    s0, s1, s2 = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]  # 2 sin(t) k
    # atan2 rather than acos(c): acos loses digits near 0 and pi (1e-9 rad at pi - 1e-7), atan2 nowhere
    t = math.atan2(0.5 * math.sqrt(s0 * s0 + s1 * s1 + s2 * s2), c)
    if t < SMALL:
        f = 0.5 + t * t / 12.0  # t / (2 sin t)
    elif math.pi - t > NEAR_PI:
        f = 0.5 * t / math.sin(t)
    else:  # R = c I + sin(t) [k]x + (1 - c) k k^T: the axis from the symmetric part, its sign from the skew part
        d0, d1, d2 = R[0, 0] - c, R[1, 1] - c, R[2, 2] - c  # (1 - c) k_i^2
        one_c = 1.0 - c
        if d0 >= d1 and d0 >= d2:
            k0 = math.sqrt(max(d0, 0.0) / one_c)
            k0 = -k0 if s0 < 0.0 else k0
            k1, k2 = (R[0, 1] + R[1, 0]) / (2.0 * one_c * k0), (R[0, 2] + R[2, 0]) / (2.0 * one_c * k0)
        elif d1 >= d2:
            k1 = math.sqrt(max(d1, 0.0) / one_c)
            k1 = -k1 if s1 < 0.0 else k1
            k0, k2 = (R[0, 1] + R[1, 0]) / (2.0 * one_c * k1), (R[1, 2] + R[2, 1]) / (2.0 * one_c * k1)
        else:
            k2 = math.sqrt(max(d2, 0.0) / one_c)
            k2 = -k2 if s2 < 0.0 else k2
            k0, k1 = (R[0, 2] + R[2, 0]) / (2.0 * one_c * k2), (R[1, 2] + R[2, 1]) / (2.0 * one_c * k2)
        n = math.sqrt(k0 * k0 + k1 * k1 + k2 * k2)
        w[0], w[1], w[2] = t * k0 / n, t * k1 / n, t * k2 / n
        return
    w[0], w[1], w[2] = f * s0, f * s1, f * s2


log_into = leaf(_log_into)


def _error_into(w: np.ndarray, w_d: np.ndarray, R: np.ndarray, R_d: np.ndarray, E: np.ndarray, e: np.ndarray) -> None:
    """e = log(exp(w) exp(w_d)^T) (3,) [rad]: the rotation from R_d to R, in the world frame.

    ``w``, ``w_d`` (3,): the rotation vectors of R and R_d; ``R``, ``R_d``, ``E`` (3, 3): scratch.
    """
    exp_into(w[0], w[1], w[2], R)
    exp_into(w_d[0], w_d[1], w_d[2], R_d)
    for a in range(3):
        for b in range(3):
            E[a, b] = R[a, 0] * R_d[b, 0] + R[a, 1] * R_d[b, 1] + R[a, 2] * R_d[b, 2]
    log_into(E, e)


error_into = leaf(_error_into)

__all__ = ["NEAR_PI", "SMALL", "error_into", "exp_into", "log_into"]
