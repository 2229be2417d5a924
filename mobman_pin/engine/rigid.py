"""Rigid-body algorithms on any robot's packed tree, in the reduced velocities: plain numba-compatible leaves.

The compiled engine's dynamics for a robot that has no closed forms. On the
tree of :func:`mobman_pin.engine.tree.pack_tree` (the planar root, revolute,
prismatic and wheel joints; locked joints are fused into their bodies by the
model already), at the public (q (nq,), v (nv,)):

* :func:`forward_into`: one pass root to leaves, into a :class:`TreeWork`:
  each joint's world placement, its motion columns in the reduced velocities,
  its spatial velocity and its bias acceleration (the acceleration at v' = 0);
* :func:`reduced_dynamics_into`: eq. 7's Mbar = E^T M E (a composite-rigid-body
  pass), Vbar = E^T (C E v + M Edot v) and Gbar = E^T G (a recursive
  Newton-Euler pass), without forming M or E;
* :func:`point_terms_into`, :func:`angular_terms_into`: a body point's
  Jacobian (3, nv) and drift Jdot v (3,), and the body's angular ones;
* :func:`energy_from`: T + U [J].

Conventions: spatial vectors are [linear; angular] (Pinocchio's order), all
in the world frame and taken at the world origin O (Featherstone's
world-frame formulation): a body's twist is [v_O; w] with v_O the velocity of
the body point at O, a joint's motion column is [p x a; a] (revolute, axis a
through p) or [a; 0] (prismatic).

The reduced velocities are the wheel rates and the joint rates: E maps them to
Pinocchio's. So the root has two motion columns, one per wheel: with
(xdot, ydot, phidot) = S_b v_w (eq. 3), the root's column of wheel w is
S_b[0, w] e_x + S_b[1, w] e_y + S_b[2, w] [(y, -x, 0); e_z]. At constant
wheel rates the base moves on a screw of constant twist (a circle at a
constant speed), so the root's bias acceleration is exactly zero: Edot v
needs no term of its own. A wheel's own column maps to the same reduced
index as the root's column of that wheel, so Mbar sums both, as E^T M E does.

``tests/test_rigid.py`` holds every output to Pinocchio (crba, rnea,
computeGeneralizedGravity, frame Jacobians and their time variation, through
the velocity map E) on the paper robot, TIAGo, Stretch and Albert, and the
drift to finite differences of J along the motion.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import jit, leaf
from .tree import PRISMATIC, ROOT, Tree, joint_placements


class TreeWork(NamedTuple):
    """The scratch and the per-joint results of :func:`forward_into` (nj joints; every array written in place)."""

    oR: np.ndarray  #: (nj, 3, 3) the joints' world rotations
    ot: np.ndarray  #: (nj, 3) their world origins [m]
    col: np.ndarray  #: (nj, 2, 6) the joints' motion columns per unit reduced rate (the root: 2; others: 1 in col[j, 0])
    twist: np.ndarray  #: (nj, 6) the bodies' twists at O [m/s, rad/s]
    bias: np.ndarray  #: (nj, 6) the bodies' spatial accelerations at v' = 0 [m/s^2, rad/s^2]
    force: np.ndarray  #: (nj, 6) RNEA's forces at O, velocity terms [N, N m]
    weight: np.ndarray  #: (nj, 6) RNEA's forces at O, gravity terms [N, N m]
    composite: np.ndarray  #: (nj, 10) the composite spatial inertias at O: m, h = m c (3), I_O (xx, xy, xz, yy, yz, zz)


@jit
def new_work(T: Tree) -> TreeWork:
    """Scratch for :func:`forward_into` on tree ``T``."""
    nj = T.parent.shape[0]
    oR = np.zeros((nj, 3, 3))
    for a in range(3):
        oR[0, a, a] = 1.0  # the universe: identity at O
    return TreeWork(oR, np.zeros((nj, 3)), np.zeros((nj, 2, 6)), np.zeros((nj, 6)), np.zeros((nj, 6)), np.zeros((nj, 6)),
                    np.zeros((nj, 6)), np.zeros((nj, 10)))  # fmt: skip


@leaf
def n_columns(kind: int) -> int:
    """How many reduced motion columns a joint of ``kind`` has: 2 for the root (one per wheel), 1 otherwise."""
    return 2 if kind == ROOT else 1


@leaf
def column_index(T: Tree, j: int, c: int) -> int:
    """The reduced velocity index of joint j's column c: the root's are the wheels 0 and 1."""
    return c if T.kind[j] == ROOT else T.v_index[j]


@leaf
def forward_into(q: np.ndarray, v: np.ndarray, T: Tree, W: TreeWork) -> None:
    """The pass root to leaves at the public (q, v): placements, motion columns, twists and bias accelerations into W."""
    parent, kind, axis, v_index, drive = T.parent, T.kind, T.axis, T.v_index, T.drive
    oR, ot, col, twist, bias = W.oR, W.ot, W.col, W.twist, W.bias
    joint_placements(q, T, oR, ot)
    nj = parent.shape[0]
    for j in range(1, nj):
        if kind[j] == ROOT:
            c, s = math.cos(q[2]), math.sin(q[2])
            h, k = 0.5 * drive[0], 0.5 * drive[0] / drive[1]
            x, y = ot[j, 0], ot[j, 1]
            for w in range(2):
                sign = drive[2 + w]
                xd, yd, pd = h * c * sign, h * s * sign, (k if w == 0 else -k) * sign
                col[j, w, 0], col[j, w, 1], col[j, w, 2] = xd + pd * y, yd - pd * x, 0.0
                col[j, w, 3], col[j, w, 4], col[j, w, 5] = 0.0, 0.0, pd
            for r in range(6):
                twist[j, r] = col[j, 0, r] * v[0] + col[j, 1, r] * v[1]
                bias[j, r] = 0.0  # a constant screw at constant wheel rates (module doc)
            continue
        a = axis[j]
        wx = oR[j, 0, 0] * a[0] + oR[j, 0, 1] * a[1] + oR[j, 0, 2] * a[2]
        wy = oR[j, 1, 0] * a[0] + oR[j, 1, 1] * a[1] + oR[j, 1, 2] * a[2]
        wz = oR[j, 2, 0] * a[0] + oR[j, 2, 1] * a[1] + oR[j, 2, 2] * a[2]
        if kind[j] == PRISMATIC:
            col[j, 0, 0], col[j, 0, 1], col[j, 0, 2], col[j, 0, 3], col[j, 0, 4], col[j, 0, 5] = wx, wy, wz, 0.0, 0.0, 0.0
        else:  # REVOLUTE or WHEEL: [p x a; a]
            px, py, pz = ot[j, 0], ot[j, 1], ot[j, 2]
            col[j, 0, 0], col[j, 0, 1], col[j, 0, 2] = py * wz - pz * wy, pz * wx - px * wz, px * wy - py * wx
            col[j, 0, 3], col[j, 0, 4], col[j, 0, 5] = wx, wy, wz
        p = parent[j]
        rate = v[v_index[j]]
        # the joint's own twist m = col rate; twist_j = twist_p + m; bias_j = bias_p + twist_j x m (the motion cross product)
        m0, m1, m2 = col[j, 0, 0] * rate, col[j, 0, 1] * rate, col[j, 0, 2] * rate
        m3, m4, m5 = col[j, 0, 3] * rate, col[j, 0, 4] * rate, col[j, 0, 5] * rate
        v0, v1, v2 = twist[p, 0] + m0, twist[p, 1] + m1, twist[p, 2] + m2
        w0, w1, w2 = twist[p, 3] + m3, twist[p, 4] + m4, twist[p, 5] + m5
        twist[j, 0], twist[j, 1], twist[j, 2], twist[j, 3], twist[j, 4], twist[j, 5] = v0, v1, v2, w0, w1, w2
        bias[j, 0] = bias[p, 0] + (w1 * m2 - w2 * m1) + (v1 * m5 - v2 * m4)
        bias[j, 1] = bias[p, 1] + (w2 * m0 - w0 * m2) + (v2 * m3 - v0 * m5)
        bias[j, 2] = bias[p, 2] + (w0 * m1 - w1 * m0) + (v0 * m4 - v1 * m3)
        bias[j, 3] = bias[p, 3] + (w1 * m5 - w2 * m4)
        bias[j, 4] = bias[p, 4] + (w2 * m3 - w0 * m5)
        bias[j, 5] = bias[p, 5] + (w0 * m4 - w1 * m3)


@leaf
def _body_inertia_at_origin(T: Tree, W: TreeWork, j: int, out: np.ndarray) -> None:
    """Body j's spatial inertia at O, world frame, into out (10,): m, h = m c (c its world centre of mass), I_O.

    I_O = R Ic R^T + m (|c|^2 1 - c c^T), the body's rotational inertia about O (xx, xy, xz, yy, yz, zz). The
    spatial inertia is [[m 1, -[h]x], [[h]x, I_O]]: I x = [m x_lin - h x x_ang; h x x_lin + I_O x_ang].
    """
    R, com, Ic = W.oR[j], T.com[j], T.inertia[j]
    m = T.mass[j]
    cx = W.ot[j, 0] + R[0, 0] * com[0] + R[0, 1] * com[1] + R[0, 2] * com[2]
    cy = W.ot[j, 1] + R[1, 0] * com[0] + R[1, 1] * com[1] + R[1, 2] * com[2]
    cz = W.ot[j, 2] + R[2, 0] * com[0] + R[2, 1] * com[1] + R[2, 2] * com[2]
    # B = R Ic (row a: R[a, :] Ic), then (B R^T)[a, b] = B[a, :] . R[b, :]
    b00 = R[0, 0] * Ic[0, 0] + R[0, 1] * Ic[1, 0] + R[0, 2] * Ic[2, 0]
    b01 = R[0, 0] * Ic[0, 1] + R[0, 1] * Ic[1, 1] + R[0, 2] * Ic[2, 1]
    b02 = R[0, 0] * Ic[0, 2] + R[0, 1] * Ic[1, 2] + R[0, 2] * Ic[2, 2]
    b10 = R[1, 0] * Ic[0, 0] + R[1, 1] * Ic[1, 0] + R[1, 2] * Ic[2, 0]
    b11 = R[1, 0] * Ic[0, 1] + R[1, 1] * Ic[1, 1] + R[1, 2] * Ic[2, 1]
    b12 = R[1, 0] * Ic[0, 2] + R[1, 1] * Ic[1, 2] + R[1, 2] * Ic[2, 2]
    b20 = R[2, 0] * Ic[0, 0] + R[2, 1] * Ic[1, 0] + R[2, 2] * Ic[2, 0]
    b21 = R[2, 0] * Ic[0, 1] + R[2, 1] * Ic[1, 1] + R[2, 2] * Ic[2, 1]
    b22 = R[2, 0] * Ic[0, 2] + R[2, 1] * Ic[1, 2] + R[2, 2] * Ic[2, 2]
    cc = cx * cx + cy * cy + cz * cz
    out[0], out[1], out[2], out[3] = m, m * cx, m * cy, m * cz
    out[4] = b00 * R[0, 0] + b01 * R[0, 1] + b02 * R[0, 2] + m * (cc - cx * cx)
    out[5] = b00 * R[1, 0] + b01 * R[1, 1] + b02 * R[1, 2] - m * cx * cy
    out[6] = b00 * R[2, 0] + b01 * R[2, 1] + b02 * R[2, 2] - m * cx * cz
    out[7] = b10 * R[1, 0] + b11 * R[1, 1] + b12 * R[1, 2] + m * (cc - cy * cy)
    out[8] = b10 * R[2, 0] + b11 * R[2, 1] + b12 * R[2, 2] - m * cy * cz
    out[9] = b20 * R[2, 0] + b21 * R[2, 1] + b22 * R[2, 2] + m * (cc - cz * cz)


@leaf
def inertia_times(I: np.ndarray, x0: float, x1: float, x2: float, x3: float, x4: float, x5: float) -> tuple[float, float, float, float, float, float]:  # fmt: skip
    """The spatial inertia I (10,) of :func:`_body_inertia_at_origin` times the spatial vector x = [lin; ang] (6 numbers)."""
    m, hx, hy, hz = I[0], I[1], I[2], I[3]
    f0 = m * x0 - (hy * x5 - hz * x4)
    f1 = m * x1 - (hz * x3 - hx * x5)
    f2 = m * x2 - (hx * x4 - hy * x3)
    n0 = hy * x2 - hz * x1 + I[4] * x3 + I[5] * x4 + I[6] * x5
    n1 = hz * x0 - hx * x2 + I[5] * x3 + I[7] * x4 + I[8] * x5
    n2 = hx * x1 - hy * x0 + I[6] * x3 + I[8] * x4 + I[9] * x5
    return f0, f1, f2, n0, n1, n2


@leaf
def reduced_dynamics_into(T: Tree, W: TreeWork, v: np.ndarray, Mbar: np.ndarray, Vbar: np.ndarray, Gbar: np.ndarray) -> None:
    """Eq. 7's Mbar (nv, nv), Vbar (nv,) and Gbar (nv,) at the state of :func:`forward_into` (v: the same v)."""
    parent, kind, gravity = T.parent, T.kind, T.gravity
    col, twist, bias, force, weight, Ic = W.col, W.twist, W.bias, W.force, W.weight, W.composite
    nj, nv = parent.shape[0], Mbar.shape[0]
    for a in range(nv):
        Vbar[a], Gbar[a] = 0.0, 0.0
        for b in range(nv):
            Mbar[a, b] = 0.0
    gx, gy, gz = -gravity[0], -gravity[1], -gravity[2]  # the world accelerates up at g (RNEA's gravity)
    # --- each body: its spatial inertia at O into Ic[j], its Newton-Euler forces into force[j] and weight[j]
    for j in range(nj - 1, 0, -1):
        I = Ic[j]
        _body_inertia_at_origin(T, W, j, I)
        # f = I a + twist x* (I twist): a the bias acceleration (v' = 0)
        f0, f1, f2, n0, n1, n2 = inertia_times(I, bias[j, 0], bias[j, 1], bias[j, 2], bias[j, 3], bias[j, 4], bias[j, 5])
        v0, v1, v2, w0, w1, w2 = twist[j, 0], twist[j, 1], twist[j, 2], twist[j, 3], twist[j, 4], twist[j, 5]
        h0, h1, h2, k0, k1, k2 = inertia_times(I, v0, v1, v2, w0, w1, w2)
        # twist x* h: [w x h_lin; w x h_ang + v x h_lin]
        force[j, 0] = f0 + w1 * h2 - w2 * h1
        force[j, 1] = f1 + w2 * h0 - w0 * h2
        force[j, 2] = f2 + w0 * h1 - w1 * h0
        force[j, 3] = n0 + w1 * k2 - w2 * k1 + v1 * h2 - v2 * h1
        force[j, 4] = n1 + w2 * k0 - w0 * k2 + v2 * h0 - v0 * h2
        force[j, 5] = n2 + w0 * k1 - w1 * k0 + v0 * h1 - v1 * h0
        # the weight: I [g_up; 0] = [m g_up; h x g_up]
        m, hx, hy, hz = I[0], I[1], I[2], I[3]
        weight[j, 0], weight[j, 1], weight[j, 2] = m * gx, m * gy, m * gz
        weight[j, 3], weight[j, 4], weight[j, 5] = hy * gz - hz * gy, hz * gx - hx * gz, hx * gy - hy * gx
    # --- leaves to root: accumulate, project on the columns, and the mass matrix column by column
    for j in range(nj - 1, 0, -1):
        I = Ic[j]
        for c in range(n_columns(kind[j])):
            a = column_index(T, j, c)
            s = col[j, c]
            tv = tg = 0.0
            for r in range(6):
                tv += s[r] * force[j, r]
                tg += s[r] * weight[j, r]
            Vbar[a] += tv
            Gbar[a] += tg
            # F = Ic_j s (the composite inertia of j's subtree), then s_k . F for every column of j and of each ancestor k
            F0, F1, F2, F3, F4, F5 = inertia_times(I, s[0], s[1], s[2], s[3], s[4], s[5])
            k = j
            while k > 0:
                for d in range(n_columns(kind[k])):
                    b = column_index(T, k, d)
                    u = col[k, d]
                    val = u[0] * F0 + u[1] * F1 + u[2] * F2 + u[3] * F3 + u[4] * F4 + u[5] * F5
                    Mbar[b, a] += val
                    if k != j:
                        Mbar[a, b] += val
                k = parent[k]
        p = parent[j]
        if p > 0:
            for r in range(6):
                force[p, r] += force[j, r]
                weight[p, r] += weight[j, r]
            for r in range(10):
                Ic[p, r] += I[r]


@leaf
def _jacobian_into(T: Tree, W: TreeWork, joint: int, p: tuple[float, float, float], angular: bool, J: np.ndarray) -> None:
    """J (3, nv) of ``joint``'s body: the world point p's velocity, or (``angular``) the body's angular velocity."""
    px, py, pz = p
    parent, kind, col = T.parent, T.kind, W.col
    for r in range(3):
        for a in range(J.shape[1]):
            J[r, a] = 0.0
    k = joint
    while k > 0:
        for d in range(n_columns(kind[k])):
            a = column_index(T, k, d)
            u = col[k, d]
            if angular:
                J[0, a] += u[3]
                J[1, a] += u[4]
                J[2, a] += u[5]
            else:  # the column's velocity at p: u_lin + u_ang x p
                J[0, a] += u[0] + (u[4] * pz - u[5] * py)
                J[1, a] += u[1] + (u[5] * px - u[3] * pz)
                J[2, a] += u[2] + (u[3] * py - u[4] * px)
        k = parent[k]


@leaf
def point_terms_into(T: Tree, W: TreeWork, joint: int, p: tuple[float, float, float], J: np.ndarray, Jdv: np.ndarray) -> None:
    """The world point p [m] moving with ``joint``'s body: its velocity is J v (J (3, nv) into J) and Jdot v into Jdv (3,).

    Jdot v is the point's acceleration at v' = 0: bias_lin + alpha x p + w x pdot.
    """
    _jacobian_into(T, W, joint, p, False, J)
    px, py, pz = p
    t, b = W.twist[joint], W.bias[joint]
    vx, vy, vz = t[0] + (t[4] * pz - t[5] * py), t[1] + (t[5] * px - t[3] * pz), t[2] + (t[3] * py - t[4] * px)
    Jdv[0] = b[0] + (b[4] * pz - b[5] * py) + (t[4] * vz - t[5] * vy)
    Jdv[1] = b[1] + (b[5] * px - b[3] * pz) + (t[5] * vx - t[3] * vz)
    Jdv[2] = b[2] + (b[3] * py - b[4] * px) + (t[3] * vy - t[4] * vx)


@leaf
def angular_terms_into(T: Tree, W: TreeWork, joint: int, J: np.ndarray, Jdv: np.ndarray) -> None:
    """``joint``'s body's angular velocity (world) is J v (J (3, nv) into J); its Jdot v (3,) into Jdv."""
    _jacobian_into(T, W, joint, (0.0, 0.0, 0.0), True, J)
    for r in range(3):
        Jdv[r] = W.bias[joint, 3 + r]


@leaf
def frame_placement(T: Tree, W: TreeWork, frame: int, R: np.ndarray, t: np.ndarray) -> int:
    """Frame ``frame``'s world placement into (R (3, 3), t (3,)) [m]; returns the joint it moves with."""
    j = T.frame_joint[frame]
    oR, ot, fR, ft = W.oR[j], W.ot[j], T.frame_R[frame], T.frame_t[frame]
    for a in range(3):
        t[a] = ot[a] + oR[a, 0] * ft[0] + oR[a, 1] * ft[1] + oR[a, 2] * ft[2]
        for b in range(3):
            R[a, b] = oR[a, 0] * fR[0, b] + oR[a, 1] * fR[1, b] + oR[a, 2] * fR[2, b]
    return j


@leaf
def energy_from(T: Tree, W: TreeWork, Mbar: np.ndarray, v: np.ndarray) -> float:
    """T + U [J]: 0.5 v^T Mbar v and each body's m g height (-m g . c), at the placements of :func:`forward_into`."""
    kinetic = 0.0
    n = v.shape[0]
    for a in range(n):
        for b in range(n):
            kinetic += 0.5 * v[a] * Mbar[a, b] * v[b]
    potential = 0.0
    g = T.gravity
    for j in range(1, T.parent.shape[0]):
        R, com = W.oR[j], T.com[j]
        for a in range(3):
            c = W.ot[j, a] + R[a, 0] * com[0] + R[a, 1] * com[1] + R[a, 2] * com[2]
            potential -= T.mass[j] * g[a] * c
    return kinetic + potential


__all__ = [
    "TreeWork", "angular_terms_into", "column_index", "energy_from", "forward_into", "frame_placement", "n_columns", "new_work",
    "point_terms_into", "reduced_dynamics_into",
]
