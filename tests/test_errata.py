"""One test per misprint of the paper (docs/errata.md): the printed form differs, and how.

Each test checks the printed form against Pinocchio or an independent
derivation, and shows the exact size of the difference.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import nnls

from mobman_pin import ClosedFormModel, MobileManipulator, PaperParams
from mobman_pin.verify import random_state


@pytest.fixture(scope="module")
def printed() -> ClosedFormModel:
    return ClosedFormModel(form="printed")


def _link_com(robot: MobileManipulator, q: np.ndarray, joint: str) -> np.ndarray:
    """World position of the centre of mass of the body of ``joint``, from Pinocchio."""
    pin.forwardKinematics(robot.model, robot.data, robot.model_configuration(q))
    j = robot.model.getJointId(joint)
    return robot.data.oMi[j].act(robot.model.inertias[j].lever)


def test_E1_eq4_yA_needs_sin(robot, printed, rng):
    """Printed y_A has l2 cos th2 cos(phi+th1); Pinocchio's A has l2 cos th2 sin(phi+th1)."""
    l2 = robot.params.l2
    for _ in range(50):
        q, _, _ = random_state(rng)
        a = q[2] + q[3]
        diff = printed.end_effector(q) - robot.end_effector(q)
        np.testing.assert_allclose(diff, [0.0, l2 * np.cos(q[4]) * (np.cos(a) - np.sin(a)), 0.0], atol=1e-13)
    q = np.array([0.0, 0.0, np.pi / 8, np.pi / 8, 0.3, 0.2])  # phi + th1 = pi/4: the misprint is invisible
    np.testing.assert_allclose(printed.end_effector(q), robot.end_effector(q), atol=1e-14)


def test_E2_eq18_y3_has_r2_for_l2(robot, printed, rng):
    p = robot.params
    for _ in range(50):
        q, _, _ = random_state(rng)
        com3 = _link_com(robot, q, "theta3")
        diff = printed.com_positions(q)[2] - com3
        np.testing.assert_allclose(diff, [0.0, (p.r2 - p.l2) * np.cos(q[4]) * np.sin(q[2] + q[3]), 0.0], atol=1e-13)
        np.testing.assert_allclose(ClosedFormModel().com_positions(q)[2], com3, atol=1e-13)


def test_E3_eq16_z1_is_r1(robot, rng):
    """Eq. 16 prints z_1 = t1; eq. 20's m1 g r1 and Pinocchio's link 1 put it at r1."""
    for _ in range(10):
        q, _, _ = random_state(rng)
        assert _link_com(robot, q, "theta1")[2] == pytest.approx(robot.params.r1, abs=1e-14)
        assert ClosedFormModel().com_positions(q)[0][2] == pytest.approx(robot.params.r1)


def test_E4_eq19_omits_vertical_velocities(robot, rng):
    """M(corrected) - M(eq. 19 as printed) = m2 a2 a2^T + m3 a3 a3^T, with zdot_i = a_i . qdot."""
    p = robot.params
    as_printed = ClosedFormModel(form="eq19")
    for _ in range(50):
        q, _, _ = random_state(rng)
        t2, t23 = q[4], q[4] + q[5]
        a2 = np.array([0, 0, 0, 0, p.r2 * np.cos(t2), 0.0])  # zdot_2 (eq. 17)
        a3 = np.array([0, 0, 0, 0, p.l2 * np.cos(t2) + p.r3 * np.cos(t23), p.r3 * np.cos(t23)])  # zdot_3
        expected = p.m2 * np.outer(a2, a2) + p.m3 * np.outer(a3, a3)
        np.testing.assert_allclose(robot.mass_matrix(q) - as_printed.mass_matrix(q), expected, atol=1e-12)


def test_E5_dU_dth2_stray_term(robot, printed, rng):
    """Printed dU/dth2 adds r3 cos(th2+th3) (a length, not a torque) to Pinocchio's G."""
    r3 = robot.params.r3
    for _ in range(50):
        q, _, _ = random_state(rng)
        diff = printed.gravity(q) - robot.gravity(q)
        np.testing.assert_allclose(diff, [0, 0, 0, 0, r3 * np.cos(q[4] + q[5]), 0], atol=1e-12)


def test_E6_B_without_phi_row_makes_STB_singular(robot, printed, rng):
    for _ in range(20):
        q, _, _ = random_state(rng)
        S = robot.S(q)
        STB = S.T @ printed.B(q)
        assert abs(np.linalg.det(STB)) < 1e-14  # singular: the two wheel columns are equal
        np.testing.assert_allclose(STB[:, 0], STB[:, 1])
        np.testing.assert_allclose(S.T @ robot.B(q), np.eye(5), atol=1e-14)


def test_E7_D_is_half_the_track(rng):
    """With D read as the distance between the wheels (printed), eq. 3 breaks rolling."""
    p = PaperParams()
    track = 2 * p.D  # the printed meaning of D
    from mobman_pin import DifferentialDrive

    for _ in range(20):
        q, v, _ = random_state(rng)
        v[1] = -v[0]  # turn on the spot
        qdot = DifferentialDrive(p.R, track, 3).S(q) @ v  # eq. 3 with the printed D
        # the right wheel's centre, at -D n from P, moves at phidot * D along the heading
        right_wheel_speed = qdot[2] * p.D
        assert right_wheel_speed == pytest.approx(0.5 * p.R * v[0])  # half of R w_r: the wheels would slip
        qdot = DifferentialDrive(p.R, p.D, 3).S(q) @ v  # D as the half track
        assert qdot[2] * p.D == pytest.approx(p.R * v[0])


def test_E8_output_with_P_has_rank_4(rng):
    """Eq. 5's X with the base point P: rank J = 4 at every q; with the look-ahead point, 5."""
    from mobman_pin.closed_form import _generated as gen

    cf = ClosedFormModel()
    for _ in range(100):
        q, _, _ = random_state(rng)
        J_P = gen.output_jacobian_q_corrected(q, cf.p, 0.0) @ cf.S(q)
        s = np.linalg.svd(J_P, compute_uv=False)
        assert s[4] < 1e-15 * s[0]
        np.testing.assert_allclose(J_P[3] * np.sin(q[2]), J_P[4] * np.cos(q[2]), atol=1e-15)  # proportional rows
        if abs(np.sin(q[5])) > 0.05:  # away from the arm's own (stretched/folded) singularity
            assert np.linalg.matrix_rank(cf.output_jacobian(q)) == 5


def test_E9_eq7_V_has_six_entries(closed, rng):
    """The appendix lists V = [V_x, V_y, V_th1, V_th2, V_th3]; V_phi is missing and is not zero."""
    worst = 0.0
    for _ in range(20):
        q, _, _ = random_state(rng)
        worst = max(worst, abs(closed.coriolis(q, rng.normal(size=6))[2]))
    assert worst > 1e-2


def test_E10_eq8_V_needs_the_factor_v(robot, rng):
    """Printed Vbarbar = Vbar - Mbar J^-1 Jdot is a matrix; with the factor v it closes eq. 8."""
    q, v, tau = random_state(rng)
    rd = robot.reduced_dynamics(q, v)
    J, Jdot = robot.output_jacobian(q), robot.output_jacobian_dot(q, v)
    ts = robot.task_space_dynamics(q, v)
    Xdd = J @ robot.forward_dynamics(q, v, tau) + Jdot @ v
    np.testing.assert_allclose(ts.M @ Xdd + ts.V + ts.G, tau, rtol=1e-8, atol=1e-8)
    # as printed, Vbar - Mbar J^-1 Jdot: a vector minus a matrix; the only reading that closes eq. 8 is the
    # matrix applied to v (and the Vbar term once): the printed term without v misses M J^-1 Jdot v
    missing = rd.Mbar @ np.linalg.solve(J, Jdot @ v)
    assert np.abs(missing).max() > 1e-3 * np.abs(tau).max()
    np.testing.assert_allclose(ts.V, rd.Vbar - missing, rtol=1e-10, atol=1e-10)


def test_E14_printed_X_unreachable():
    """X_s, X_d of section 5 with the printed angles: no d >= 0, l1, l2, l3 >= 0 fit them.

    With (x, y, phi, th) given, x_A, y_A, z_A (eq. 4, corrected) are linear in
    (d, l1, l2, l3); six equations (start and goal) have no non-negative solution.
    """
    rows, rhs = [], []
    for (x, y, phi, t1, t2, t3), XA in (
        ((0, 0, 0, 0, 60, 120), (2, 0, 1)),
        ((5, 4, 30, 60, 10, 20), (5, 5.97, 1)),
    ):
        phi, t1, t2, t3 = np.radians([phi, t1, t2, t3])
        a = phi + t1
        rows += [
            [np.cos(phi), 0, np.cos(t2) * np.cos(a), np.cos(t2 + t3) * np.cos(a)],
            [np.sin(phi), 0, np.cos(t2) * np.sin(a), np.cos(t2 + t3) * np.sin(a)],
            [0, 1, np.sin(t2), np.sin(t2 + t3)],
        ]
        rhs += [XA[0] - x, XA[1] - y, XA[2]]
    sol, residual = nnls(np.array(rows), np.array(rhs))
    assert residual > 0.5  # metres: far from any consistent robot
    # the printed start alone needs x_A = d + l2/2 - l3 = 2 with z_A = l1 + 0.866 l2 = 1
    # (so l2 < 1.155, d > 1.42), while the goal's x_A = 5 + d cos 30 deg = 5 needs d = 0.


# ---------------------------------------------------------------- section 4
def test_E11_eq10_sign_of_the_repulsion():
    """Eq. 10's F_oi = +grad phi_oi points into the obstacle; eq. 14 (= -grad phi_oi) points out."""
    from mobman_pin.control.potentials import Firas
    from mobman_pin.geometry.obstacles import Sphere

    obs, firas, h = Sphere(center=np.zeros(3), radius=0.5), Firas(k0=1.0, rho0=1.0), 1e-6
    x = np.array([0.8, 0.1, 0.0])

    def phi(p):
        return firas.potential(obs.distance_to_point(p).distance)

    grad_phi = np.array([(phi(x + h * e) - phi(x - h * e)) / (2 * h) for e in np.eye(3)])
    printed = grad_phi  # eq. 10
    eq14 = firas.force(obs.distance_to_point(x).distance, obs.distance_to_point(x).gradient)
    assert printed @ x < 0 < eq14 @ x  # printed: towards the centre; eq. 14: away
    np.testing.assert_allclose(eq14, -grad_phi, rtol=1e-6)


def test_E12_eq12_damping_is_not_a_gradient(rng):
    """-d phi_d / dX of eq. 11 is -kp (X - X_d) alone; eq. 12's -kp Xdot is a separate damping term."""
    from mobman_pin.control.potentials import Attractive

    att, h = Attractive(np.zeros(5), kp=2.0, kv=2.0), 1e-6
    X, Xdot = rng.normal(size=5), rng.normal(size=5)
    grad = np.array([(att.potential(X + h * e) - att.potential(X - h * e)) / (2 * h) for e in np.eye(5)])
    np.testing.assert_allclose(-grad, -2.0 * X, atol=1e-8)  # no Xdot in the gradient
    printed = -2.0 * X - 2.0 * Xdot  # eq. 12 as printed, called the gradient
    assert np.abs(printed + grad).max() > 0.1
    np.testing.assert_allclose(att.force(X, Xdot), printed)  # kept as gradient + damping, kv = kp


def test_E13_torque_law_omits_G():
    """See tests/test_control.py::test_corrected_law_holds_the_goal_printed_law_falls (the printed law drops the arm)."""
    from mobman_pin.pipeline import run_scenario
    from mobman_pin.scenario import paper_scenario

    sc = paper_scenario().replace(obstacles=(), duration=2.0)
    corrected = run_scenario(sc, law="corrected").result
    printed = run_scenario(sc, law="printed").result
    # without G the arm sags: z_A falls below the corrected run's by more than 10 cm at some time
    assert np.max(corrected.X[:, 2] - printed.X[:, 2]) > 0.1


def test_E16_eq14_gradient_is_3d_but_X_is_5d(robot):
    """Eq. 10 adds F_oi = k (.) [drho/dx, drho/dy, drho/dz] (3-D) to F_d (5-D): the sum needs a map.

    The whole-body law maps each 3-D force through its point's Jacobian; the
    paper mode puts A's force in X[0:3] and the base's (x, y) part in X[3:5].
    Both leave a 5-vector: J_p S maps v (5) to a point's velocity (3).
    """
    q = np.zeros(6)
    q[4:] = 0.5, 0.4
    JpS = robot.point_jacobian(q, robot.model.getJointId("theta3"), robot.end_effector(q))
    np.testing.assert_allclose(JpS, robot.output_jacobian(q)[:3], atol=1e-14)  # A's rows of J

