"""Pinocchio against the corrected closed forms, term by term, on seeded random states.

Tolerance: every term agrees to <= 1e-10 relative, measured as
max|pinocchio - closed| / max|closed| over the entries of the term.
"""

from __future__ import annotations

import numpy as np
import pytest

from mobman_pin import DescriptionError, InputError, MobileManipulator, ParameterError
from mobman_pin.dynamics import description
from mobman_pin.verify import compare, random_state

REL_TOL = 1e-10


def test_every_term_matches_closed_form():
    """1250 states: 5 parameter sets (default + 4 random) x 250 states, all angles in (-pi, pi]."""
    worst = compare(n_param_sets=5, states_per_set=250)
    assert len(worst) == 22  # every field of every term was compared
    bad = {k: e for k, e in worst.items() if e > REL_TOL}
    assert not bad, f"terms above {REL_TOL:g} relative: {bad}"


def test_mass_matrix_symmetric_positive_definite(robot, rng):
    for _ in range(50):
        q, _, _ = random_state(rng)
        M = robot.mass_matrix(q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0.0


def test_output_jacobian_against_finite_differences(robot, rng):
    h = 1e-6  # central differences: truncation ~ h^2, tolerance 1e-7 absolute
    for _ in range(30):
        q, v, _ = random_state(rng)
        qdot = robot.S(q) @ v
        fd = (robot.output(q + h * qdot) - robot.output(q - h * qdot)) / (2 * h)
        np.testing.assert_allclose(robot.output_jacobian(q) @ v, fd, atol=1e-7)


def test_output_jacobian_dot_against_finite_differences(robot, rng):
    """d/dt J along qdot = S v, by central differences of J (tolerance 1e-7 absolute)."""
    h = 1e-6
    for _ in range(30):
        q, v, _ = random_state(rng)
        qdot = robot.S(q) @ v
        fd = (robot.output_jacobian(q + h * qdot) - robot.output_jacobian(q - h * qdot)) / (2 * h)
        np.testing.assert_allclose(robot.output_jacobian_dot(q, v), fd, atol=1e-7)


def test_point_jacobian_against_finite_differences(robot, rng):
    """A point fixed on link 2 moves at J_p S v (central differences, tolerance 1e-7)."""
    import pinocchio as pin

    j = robot.model.getJointId("theta2")
    local = np.array([0.1, 0.02, -0.03])

    def point(q):
        pin.forwardKinematics(robot.model, robot.data, robot.model_configuration(q))
        return robot.data.oMi[j].act(local)

    h = 1e-6
    for _ in range(20):
        q, v, _ = random_state(rng)
        qdot = robot.S(q) @ v
        fd = (point(q + h * qdot) - point(q - h * qdot)) / (2 * h)
        np.testing.assert_allclose(robot.point_jacobian(q, j, point(q)) @ v, fd, atol=1e-7)
    with pytest.raises(InputError, match=r"^joint_id must be an integer in 1..6, got 9$"):
        robot.point_jacobian(q, 9, np.zeros(3))


def test_S_dot_against_finite_differences(robot, rng):
    h = 1e-6
    for _ in range(30):
        q, v, _ = random_state(rng)
        qdot = robot.S(q) @ v
        fd = (robot.S(q + h * qdot) - robot.S(q - h * qdot)) / (2 * h)
        np.testing.assert_allclose(robot.S_dot(q, v), fd, atol=1e-8)


def test_reduced_dynamics_against_full_dynamics(robot, rng):
    """Second engine inside Pinocchio: ABA on the full model plus the constraint force.

    With qdd = S v' + Sdot v, the full equation M qdd + h = B tau + A^T lambda must
    hold for some lambda (eq. 6): the residual lies in the span of A^T.
    """
    for _ in range(30):
        q, v, tau = random_state(rng)
        vdot = robot.forward_dynamics(q, v, tau)
        qdd = robot.S(q) @ vdot + robot.S_dot(q, v) @ v
        residual = robot.mass_matrix(q) @ qdd + robot.nonlinear_effects(q, robot.S(q) @ v) - robot.B(q) @ tau
        A = robot.constraint_matrix(q)[0]
        lam = residual @ A / (A @ A)
        np.testing.assert_allclose(residual, lam * A, atol=1e-9 * max(1.0, np.abs(residual).max()))


@pytest.mark.parametrize("name", ["paper", "tiago", "stretch", "albert"])
def test_reduced_dynamics_kernel_is_the_products_with_E(name, rng):
    """The public reduced terms (compiled projections, no E formed) against E^T M E, E^T (C E v + M Edot v), E^T G."""
    from mobman_pin.dynamics import robots

    r = robots.load(name)
    for _ in range(20):
        q, v = rng.uniform(-1.0, 1.0, r.nq), rng.normal(size=r.nv)
        a, b = r.reduced_dynamics(q, v), r.reduced_dynamics_unchecked(q, v)
        for x, y in ((a.Mbar, b.Mbar), (a.Vbar, b.Vbar), (a.Gbar, b.Gbar)):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * max(1.0, np.abs(y).max()))


def test_forward_dynamics_batch_is_the_single_calls(robot, rng):
    states = [random_state(rng) for _ in range(40)]
    Q, V, T = (np.array([s[i] for s in states]) for i in range(3))
    out = robot.forward_dynamics_batch(Q, V, T)
    for i in range(len(states)):
        np.testing.assert_array_equal(out[i], robot.forward_dynamics(Q[i], V[i], T[i]))


def test_task_space_dynamics_reproduces_output_acceleration(robot, rng):
    """M Xdd + V + G = B tau with Xdd = J v' + Jdot v from the reduced forward dynamics."""
    for _ in range(30):
        q, v, tau = random_state(rng)
        vdot = robot.forward_dynamics(q, v, tau)
        Xdd = robot.output_jacobian(q) @ vdot + robot.output_jacobian_dot(q, v) @ v
        ts = robot.task_space_dynamics(q, v)
        np.testing.assert_allclose(ts.M @ Xdd + ts.V + ts.G, ts.B @ tau, rtol=1e-8, atol=1e-8)


def test_energy_rate_equals_power(robot, rng):
    """dE/dt = tau . v (the constraint does no work): a conservation check of forward_dynamics."""
    h = 1e-6
    for _ in range(20):
        q, v, tau = random_state(rng)
        vdot = robot.forward_dynamics(q, v, tau)
        qdot = robot.S(q) @ v

        def energy(s):
            return robot.kinetic_energy(q + s * qdot, v + s * vdot) + robot.potential_energy(q + s * qdot)

        dE = (energy(h) - energy(-h)) / (2 * h)
        assert dE == pytest.approx(tau @ v, rel=1e-6, abs=1e-6)


def test_coordinates_are_the_papers(robot):
    """q = [x, y, phi, th1, th2, th3]; th2, th3 > 0 raise the arm; A at the rest pose."""
    p = robot.params
    assert robot.nq == 6 and robot.nv == 5
    q = np.array([1.0, 2.0, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(robot.end_effector(q), [1.0 + p.d + p.l2 + p.l3, 2.0, p.l1], atol=1e-14)
    q = np.array([0.0, 0.0, 0.0, 0.0, np.pi / 2, 0.0])
    assert robot.end_effector(q)[2] == pytest.approx(p.l1 + p.l2 + p.l3)
    q = np.array([0.0, 0.0, np.pi / 2, 0.0, 0.0, 0.0])  # heading +y
    np.testing.assert_allclose(robot.base_point(q), [0.0, robot.look_ahead], atol=1e-14)


def test_wheel_geometry_read_from_urdf(robot):
    assert robot.drive.R == robot.params.R and robot.drive.D == robot.params.D
    assert robot.look_ahead == robot.params.d


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "call, message",
    [
        (lambda r: r.mass_matrix(np.zeros(5)), "q must have shape (6,), got shape (5,)"),
        (lambda r: r.mass_matrix(np.zeros((6, 1))), "q must have shape (6,), got shape (6, 1)"),
        (lambda r: r.gravity([0, 0, np.nan, 0, 0, 0]), "q must be finite, got nan at index 2"),
        (lambda r: r.nonlinear_effects(np.zeros(6), np.zeros(5)), "qdot must have shape (6,), got shape (5,)"),
        (lambda r: r.forward_dynamics(np.zeros(6), np.zeros(5), np.zeros(6)), "tau must have shape (5,), got shape (6,)"),
        (lambda r: r.forward_dynamics(np.zeros(6), [0, np.inf, 0, 0, 0], np.zeros(5)), "v must be finite, got inf at index 1"),
        # float arrays of the right shapes take the fast path; a NaN is caught on its result and named
        (lambda r: r.forward_dynamics(np.zeros(6), np.zeros(5), np.array([0.0, 0.0, np.nan, 0.0, 0.0])), "tau must be finite, got nan at index 2"),
        (lambda r: r.forward_dynamics(np.array([0.0, 0.0, np.inf, 0.0, 0.0, 0.0]), np.zeros(5), np.zeros(5)), "q must be finite, got inf at index 2"),

        (lambda r: r.S("abc"), "q must be a numeric vector of shape (6,), got 'abc'"),
        (lambda r: r.S(["0"] * 6), "q must be a numeric vector of shape (6,), got ['0', '0', '0', '0', '0', '0']"),
        (lambda r: r.S(np.array([None] * 6)), "q must be a numeric vector of shape (6,), got array([None, None, None, None, None, None], dtype=object)"),
        (lambda r: r.S_dot(np.zeros(6), np.zeros(4)), "v must have shape (5,), got shape (4,)"),
        (lambda r: r.B(None), "q must be a numeric vector of shape (6,), got None"),
        (lambda r: r.constraint_matrix(np.zeros(7)), "q must have shape (6,), got shape (7,)"),
        (lambda r: r.reduced_dynamics(np.zeros(6), np.ones(6)), "v must have shape (5,), got shape (6,)"),
        (lambda r: r.reduced_dynamics(np.zeros(6), np.array([0.0, np.nan, 0.0, 0.0, 0.0])), "v must be finite, got nan at index 1"),  # the fast path's
        (lambda r: r.output(np.full(6, -np.inf)), "q must be finite, got -inf at index 0"),
        (lambda r: r.end_effector(np.zeros(3)), "q must have shape (6,), got shape (3,)"),
        (lambda r: r.output_jacobian(np.zeros(2)), "q must have shape (6,), got shape (2,)"),
        (lambda r: r.output_jacobian_dot(np.zeros(6), np.zeros(2)), "v must have shape (5,), got shape (2,)"),
        (lambda r: r.task_space_dynamics(np.zeros(6), [np.nan] * 5), "v must be finite, got nan at index 0"),
        (lambda r: r.task_space_dynamics(np.zeros(6), np.array([0.0, 0.0, 0.0, np.inf, 0.0])), "v must be finite, got inf at index 3"),
        (lambda r: r.forward_dynamics_batch(np.zeros((3, 5)), np.zeros((3, 5)), np.zeros((3, 5))), "Q must have shape (N, 6), got shape (3, 5)"),
        (lambda r: r.forward_dynamics_batch(np.zeros((3, 6)), np.zeros((2, 5)), np.zeros((3, 5))), "V must have shape (3, 5), got shape (2, 5)"),
        (lambda r: r.forward_dynamics_batch(np.zeros((3, 6)), np.zeros((3, 5)), np.zeros(5)), "T must have shape (3, 5), got shape (5,)"),
        (lambda r: r.forward_dynamics_batch(np.zeros((3, 6)), np.zeros((3, 5)), np.where(np.eye(3, 5) > 0, np.nan, 0.0)[::-1].copy()),
         "T must be finite, got nan at row 0, column 2"),
        (lambda r: r.forward_dynamics_batch("Q", np.zeros((3, 5)), np.zeros((3, 5))), "Q must be a numeric array of shape (N, 6), got 'Q'"),
    ],
)
def test_bad_vectors_rejected(robot, call, message):
    with pytest.raises(InputError) as err:
        call(robot)
    assert str(err.value) == message


def test_singular_output_jacobian_in_task_space(robot):
    q = np.zeros(6)  # the arm fully stretched: th3 = 0 is singular
    with pytest.raises(InputError) as err:
        robot.task_space_dynamics(q, np.zeros(5))
    assert str(err.value).startswith("the output Jacobian J is singular at q=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0] (sigma_min = ")
    assert str(err.value).endswith("threshold 1e-09): eq. 8 cannot be formed")


def test_zero_look_ahead_says_why():
    with pytest.raises(ParameterError) as err:
        MobileManipulator.from_params(look_ahead=0.0)
    assert str(err.value).startswith("look_ahead=0.0 is invalid: the base output point must lie off the axle")
    assert "rank J <= 4" in str(err.value)


def test_from_params_rejects_other_types():
    with pytest.raises(ParameterError, match="params must be a PaperParams, got dict"):
        MobileManipulator.from_params({"R": 0.1})  # type: ignore[arg-type]


def test_from_urdf_packaged_file_matches_from_params():
    a = MobileManipulator.from_urdf(description.default_urdf_path())
    b = MobileManipulator.from_params()
    q = np.array([0.3, -0.2, 0.4, 1.0, 0.5, -0.7])
    np.testing.assert_allclose(a.mass_matrix(q), b.mass_matrix(q), rtol=0, atol=1e-13)
    assert a.look_ahead == pytest.approx(b.look_ahead)


def test_from_urdf_missing_file(tmp_path):
    path = tmp_path / "nope.urdf"
    with pytest.raises(DescriptionError, match=f"URDF file not found: {path}"):
        MobileManipulator.from_urdf(path)


def test_from_urdf_malformed_file(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(DescriptionError, match=f"malformed URDF file {path}"):
        MobileManipulator.from_urdf(path)


def test_from_urdf_missing_joints_and_frames(tmp_path):
    path = tmp_path / "renamed.urdf"
    path.write_text(description.default_urdf_path().read_text().replace("left_wheel_joint", "port_wheel_joint"))
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(path)
    assert str(err.value) == (
        f"URDF file {path} has no joint 'left_wheel_joint'; its movable joints are "
        "['right_wheel_joint', 'port_wheel_joint', 'theta1', 'theta2', 'theta3']: name the wheels with wheel_joints=(RIGHT, LEFT) "
        "(--wheel-joints RIGHT LEFT)"
    )
    with pytest.raises(DescriptionError) as err:
        MobileManipulator.from_urdf(description.default_urdf_path(), ee_frame="gripper")
    assert "has no frame 'gripper' for the end effector" in str(err.value)


def test_from_urdf_asymmetric_wheels_put_P_at_their_midpoint(tmp_path, robot):
    """Wheels at y = -0.25 and +0.30: P is their midpoint, D = 0.275, and q's (x, y) is that P."""
    path = tmp_path / "skew.urdf"
    path.write_text(description.default_urdf_path().read_text().replace('xyz="0 0.25 0"', 'xyz="0 0.3 0"'))
    skew = MobileManipulator.from_urdf(path, look_ahead=0.2)
    assert skew.drive.D == pytest.approx(0.275, abs=1e-15)
    q = np.array([0.3, -0.2, 0.4, 1.0, 0.5, -0.7])
    # the arm sits 0.025 m to the right of the new P: shift the paper robot's P by that, in the heading frame
    offset = np.array([np.sin(q[2]), -np.cos(q[2])]) * 0.025
    q_paper = q.copy()
    q_paper[:2] += offset
    np.testing.assert_allclose(skew.end_effector(q), robot.end_effector(q_paper), rtol=0, atol=1e-14)


def test_mujoco_agrees_on_the_same_urdf(robot, rng):
    """A second engine: MuJoCo's M and bias forces on the URDF with the planar root (1e-12 relative)."""
    mujoco = pytest.importorskip("mujoco")
    from mobman_pin.dynamics.mujoco import mujoco_model

    model = mujoco_model(description.default_urdf_path())
    data = mujoco.MjData(model)
    M = np.zeros((6, 6))
    for _ in range(100):
        q, v, _ = random_state(rng)
        qdot = robot.S(q) @ v + rng.normal(size=6)  # any qdot: MuJoCo knows no constraint
        data.qpos[:], data.qvel[:] = q, qdot
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, M)
        Mp, hp = robot.mass_matrix(q), robot.nonlinear_effects(q, qdot)
        assert np.abs(M - Mp).max() <= 1e-12 * np.abs(Mp).max()
        assert np.abs(data.qfrc_bias - hp).max() <= 1e-12 * max(1.0, np.abs(hp).max())
