"""The simulation: energy conservation, an independent integrator, and the termination checks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mobman_pin import CollisionError, DivergenceError, LocalMinimumError, SimulationError
from mobman_pin.control.controller import ControlOutput
from mobman_pin.geometry.obstacles import Box
from mobman_pin.pipeline import run_scenario
from mobman_pin.scenario import paper_configuration, paper_scenario
from mobman_pin.sim.reference import PinocchioEngine, simulate
from mobman_pin.sim.stop import StopCriteria

Q0 = paper_configuration(0, 0, 0, (0, 60, 120))


def test_energy_conserved_without_torque(robot):
    """tau = 0: T + U is constant (the constraint does no work).

    RK4 at 1 ms drifts < 1e-7 relative over 3 s, and halving dt cuts the drift
    by more than 10 (fourth order): the drift is the integrator's, not the model's.
    """
    v0 = np.array([1.0, -0.5, 0.3, -0.2, 0.4])
    r = simulate(robot, None, Q0, v0, duration=3.0, dt=1e-3)
    assert r.status == "finished" and len(r.t) == 3001
    drift = np.max(np.abs(r.energy - r.energy[0]))
    assert drift < 1e-7 * abs(r.energy[0])
    fine = simulate(robot, None, Q0, v0, duration=3.0, dt=5e-4)
    assert np.max(np.abs(fine.energy - fine.energy[0])) < drift / 10
    assert np.max(np.abs(r.v - v0)) > 0.5  # the motion is not trivial: gravity swings the arm
    np.testing.assert_allclose(r.energy_balance, r.energy - r.energy[0], rtol=0, atol=0)  # tau = 0: no work


def test_lateral_slip_is_the_integrators_and_second_order(robot):
    """The slip of the integrated path is real (not zero by construction): 1e-7 m/s at 1 ms, /4 at 0.5 ms."""
    v0 = np.array([1.0, -0.5, 0.3, -0.2, 0.4])
    a = simulate(robot, None, Q0, v0, duration=3.0, dt=1e-3).summary()
    b = simulate(robot, None, Q0, v0, duration=3.0, dt=5e-4).summary()
    assert 1e-9 < a["max_lateral_slip"] < 1e-6
    assert 3.5 < a["max_lateral_slip"] / b["max_lateral_slip"] < 4.5
    assert a["lateral_drift"] < 1e-6


class _SlippingEngine(PinocchioEngine):
    """A broken engine: every step also moves P sideways at 1 m/s."""

    def step(self, q, v, tau, dt):
        qn, vn, vi = super().step(q, v, tau, dt)
        qn = qn.copy()
        qn[0] += -np.sin(q[2]) * dt
        qn[1] += np.cos(q[2]) * dt
        return qn, vn, vi


def test_injected_slip_is_seen(robot):
    r = simulate(robot, None, Q0, np.array([1.0, -0.5, 0.3, -0.2, 0.4]), duration=1.0, engine=_SlippingEngine(robot))
    s = r.summary()
    assert s["max_lateral_slip"] == pytest.approx(1.0, abs=1e-3)
    assert s["lateral_drift"] == pytest.approx(1.0, abs=2e-3)


def test_energy_balance_with_torque(robot):
    """E(t) - E(0) - sum_k tau_k . (RK4 integral of v over step k) stays below 1e-6 of the work (357 J; measured
    4.6e-5 J at 1 ms) and falls by > 8 when dt halves (the balance is RK4's error, fourth order).
    """
    tau = np.array([3.0, -2.0, 1.5, 8.0, -2.0])

    def push(q, v):
        X, J, _ = robot.output_kinematics_unchecked(q, v)
        return ControlOutput(tau, X, J @ v, np.zeros(0), 1.0, 0.0)

    a = simulate(robot, push, Q0, np.zeros(5), duration=2.0, dt=1e-3).summary()
    b = simulate(robot, push, Q0, np.zeros(5), duration=2.0, dt=5e-4).summary()
    assert abs(a["work"]) > 100.0
    assert a["max_abs_energy_balance"] < 1e-6 * abs(a["work"])
    assert b["max_abs_energy_balance"] < a["max_abs_energy_balance"] / 8


def test_rk4_agrees_with_an_independent_integrator(robot):
    """Each recorded step equals scipy's DOP853 (rtol 1e-12) on the public forward_dynamics with tau held."""
    r = simulate(robot, None, Q0, np.array([1.0, -0.5, 0.3, -0.2, 0.4]), duration=0.5, dt=1e-3)

    def rhs(_t, y):
        q, v = y[:6], y[6:]
        return np.concatenate([robot.S(q) @ v, robot.forward_dynamics(q, v, np.zeros(5))])

    sol = solve_ivp(rhs, (0.0, 0.5), np.concatenate([r.q[0], r.v[0]]), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=r.t[::50])
    np.testing.assert_allclose(sol.y[:6].T, r.q[::50], atol=1e-9)
    np.testing.assert_allclose(sol.y[6:].T, r.v[::50], atol=1e-9)


def test_no_obstacle_run_records_the_corrected_law(robot):
    """--no-obstacles: tau = Bbar^-1 (M F + V + G) at every recorded state where J is well conditioned,
    and v follows forward_dynamics with the recorded tau (checked by an independent integrator).
    """
    sc = paper_scenario().replace(obstacles=(), duration=1.5, limits=False, escape="none", planner="field")
    run = run_scenario(sc, robot=robot)
    r = run.result
    att = run.controller.attractive
    checked = 0
    for k in range(0, len(r.t) - 1, 25):
        if r.sigma_min[k] < run.controller.inverse.epsilon:
            continue
        q, v = r.q[k], r.v[k]
        ts = robot.task_space_dynamics(q, v)
        F = -att.kp * (robot.output(q) - att.X_d) - att.kv * robot.output_jacobian(q) @ v
        tau = np.linalg.solve(ts.B, ts.M @ F + ts.V + ts.G)
        np.testing.assert_allclose(r.tau[k], tau, rtol=1e-9, atol=1e-9 * np.abs(tau).max())
        checked += 1
        # one step of the recorded tau, integrated by scipy, lands on the next recorded state
        y0 = np.concatenate([q, v])
        sol = solve_ivp(
            lambda _t, y: np.concatenate([robot.S(y[:6]) @ y[6:], robot.forward_dynamics(y[:6], y[6:], r.tau[k])]),
            (0.0, sc.dt), y0, method="DOP853", rtol=1e-13, atol=1e-13,
        )  # fmt: skip
        np.testing.assert_allclose(sol.y[6:, -1], r.v[k + 1], atol=1e-10)
    assert checked > 40


def test_collision_ends_the_run_and_keeps_the_result(robot):
    wall = Box(center=np.array([1.6, 0.0, 0.4]), size=(0.2, 3.0, 1.0), name="wall")
    sc = paper_scenario().replace(q_goal=paper_configuration(4, 0, 0, (0, 60, 120)), obstacles=(wall,), k0=0.0, duration=5.0, planner="field")
    run = run_scenario(sc, robot=robot)
    assert isinstance(run.error, CollisionError)
    r = run.error.result
    assert r is run.result and r.status == "collision"
    assert r.clearance[-1, 0] <= 0.0 < r.clearance[0, 0]
    assert str(run.error).startswith("collision with obstacle 'wall' at t = ")
    assert 0.1 < r.t[-1] < 5.0 and np.all(np.isfinite(r.q))


def test_local_minimum_detected_not_hung_on(robot):
    """A wide wall between the robot and a goal straight ahead: the field has a minimum in front of it."""
    wall = Box(center=np.array([1.8, 0.0, 0.4]), size=(0.2, 3.0, 1.2), name="wall")
    sc = paper_scenario().replace(q_goal=paper_configuration(3.5, 0, 0, (0, 60, 120)), obstacles=(wall,), duration=30.0, planner="field")
    run = run_scenario(sc, robot=robot, stop=StopCriteria(progress_window=2.0))
    assert isinstance(run.error, LocalMinimumError), run.result.message
    assert run.result.status == "local minimum" and run.result.t[-1] < 30.0
    assert str(run.error).startswith("local minimum: ")
    assert run.result.task_error[-1] > 1.0 and np.min(run.result.clearance) > 0.0


def test_local_minimum_at_rest(robot):
    """A robot that does not move at all, away from its goal, is at rest: detected after stall_time."""

    def idle(q, v):
        X, J, _ = robot.output_kinematics_unchecked(q, v)
        return ControlOutput(robot.reduced_dynamics(q, v).Gbar, X, J @ v, np.zeros(0), 1.0, 0.0)

    X_d = robot.output(Q0) + 1.0
    with pytest.raises(LocalMinimumError, match=r"local minimum: at rest \(\|Xdot\| < 0.002 m/s for 0.2 s\) at t = 0.2"):
        simulate(robot, idle, Q0, duration=2.0, X_d=X_d, stop=StopCriteria(stall_time=0.2))


@pytest.mark.parametrize("bad, expected", [(np.nan, "non-finite torque at t = 0.005 s"), (1e9, "blow-up at t = 0.005 s")])
def test_divergence_detected(robot, bad, expected):
    calls = []

    def controller(q, v):
        calls.append(1)
        X, J, _ = robot.output_kinematics_unchecked(q, v)
        tau = np.zeros(5) if len(calls) <= 5 else np.full(5, bad)
        return ControlOutput(tau, X, J @ v, np.zeros(0), 1.0, 0.0)

    with pytest.raises(DivergenceError) as err:
        simulate(robot, controller, Q0, duration=1.0)
    assert str(err.value).startswith(expected)
    assert isinstance(err.value, SimulationError) and len(err.value.result.t) == 6


def test_bad_arguments(robot):
    from mobman_pin import InputError

    with pytest.raises(InputError, match=r"^dt must be a positive finite number, got 0.0$"):
        simulate(robot, None, Q0, duration=1.0, dt=0.0)
    with pytest.raises(InputError, match=r"^q0 must have shape \(6,\), got shape \(5,\)$"):
        simulate(robot, None, Q0[:5])


def test_a_run_of_no_step_or_of_too_many_is_refused_before_allocating(robot):
    from mobman_pin import InputError

    q0 = paper_configuration(0, 0, 0, (0, 60, 120))
    with pytest.raises(InputError) as err:
        simulate(robot, None, q0, duration=0.3, dt=0.5)
    assert str(err.value) == "dt = 0.5 s is larger than duration = 0.3 s: the run would take no step"
    with pytest.raises(InputError) as err:
        simulate(robot, None, q0, duration=1e9, dt=1e-3)  # 1e12 rows of 32 floats (t, q 6, v, tau, tau* 5 each, X 5, 5 scalars): 256 TB
    assert str(err.value) == ("duration = 1e+09 s at dt = 0.001 s is 1000000000001 recorded steps, 2.38e+05 GiB of records "
                              "(at most 4 GiB): shorten the run or coarsen dt")  # fmt: skip


def test_stop_inputs_of_a_step():
    """What the stop rules read of a step, computed by hand: a torque that is not finite counts as inf."""
    from mobman_pin.sim.stop import stop_inputs

    q, v = np.array([0.0, 1.0, 2.0]), np.array([-3.0, 2.0])
    tau, Xdot, clear = np.array([1.0, -4.0]), np.array([3.0, 4.0]), np.array([0.5, 0.2])
    assert stop_inputs(q, v, tau, Xdot, clear) == (True, 3.0, 4.0, 5.0, 0.2)
    assert stop_inputs(q, v, np.array([1.0, np.nan]), Xdot, np.zeros(0)) == (True, 3.0, np.inf, 5.0, np.inf)
    assert stop_inputs(np.array([0.0, np.inf, 0.0]), v, tau, Xdot, clear)[0] is False
    assert stop_inputs(q, np.array([np.nan, 0.0]), tau, Xdot, clear)[0] is False
