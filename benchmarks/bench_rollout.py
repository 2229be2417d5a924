"""Rollouts of the paper's scenario: per-step cost, real-time factor, and batch throughput on both cores.

1. One run of the scenario (with its obstacles) per engine, in the same process:
   - naive glue: every term through the public Pinocchio API, all
     link-obstacle pairs every step, RK4 through ``forward_dynamics``;
   - the package's Pinocchio engine (broad phase, one kinematics pass);
   - the compiled loop (``mobman_pin.engine.loop``: the whole run in numba);
   the unlimited plain law (the field planner) for 10 s, then the default run (the guided
   planner, limits; 19.6 s simulated) and the field planner's (limits, detour; 26.3 s) over
   their whole runs on both engines; and MuJoCo
   stepping the bare model (RK4, no controller, no obstacles) for comparison.
2. Batch rollouts of a sweep over gains on every core: robot-steps per
   second, without obstacles (``compiled_paper.rollout_batch``) and with them
   (``loop.simulate_batch``, one nogil thread per core over the rows).

    python benchmarks/bench_rollout.py [--quick] [--json FILE]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine, table, write_json  # noqa: E402

from mobman_pin import MobileManipulator
from mobman_pin.control.controller import ControlOutput  # noqa: E402
from mobman_pin.dynamics import description  # noqa: E402
from mobman_pin.pipeline import build_controller, run_scenario  # noqa: E402
from mobman_pin.scenario import paper_scenario  # noqa: E402
from mobman_pin.sim.reference import PinocchioEngine, simulate  # noqa: E402

#: the paper's unlimited law with the plain field: what the compiled engine runs (the default law is limited)
PAPER_LAW = {"limits": False, "escape": "none", "planner": "field"}


class NaiveController:
    """The torque law glued from public API calls, with every pair queried every step."""

    def __init__(self, robot, scenario):
        self.ref = build_controller(robot, scenario)
        self.robot = robot

    def __call__(self, q, v):
        """The torque law, glued by hand from the checked API."""
        r, c = self.robot, self.ref
        X, J, Jdot = r.output(q), r.output_jacobian(q), r.output_jacobian_dot(q, v)
        rd = r.reduced_dynamics(q, v)
        Xdot = J @ v
        pairs = c.proximity.pairs(q)  # all 12 pairs, kinematics again
        gamma = np.zeros(5)
        for p in pairs:
            if p.distance < c.firas.rho0:
                d = p.robot_point - p.obstacle_point
                f = c.firas.force(p.distance, d / np.linalg.norm(d))
                gamma += r.point_jacobian(q, p.joint, p.robot_point).T @ f
        F = c.attractive.force(X, Xdot)
        vdot, smin, lam = c.inverse.solve(J, F - Jdot @ v, c._scale)
        tau = np.linalg.solve(rd.Bbar, rd.Mbar @ vdot + rd.Vbar + rd.Gbar + gamma)
        return ControlOutput(tau, X, Xdot, c.proximity.clearances(pairs), smin, lam)


class NaiveEngine(PinocchioEngine):
    def step(self, q, v, tau, dt):
        """RK4 written out over the checked API."""
        r = self.robot
        f = lambda q_, v_: (r.S(q_) @ v_, r.forward_dynamics(q_, v_, tau))  # noqa: E731
        k1 = f(q, v)
        k2 = f(q + 0.5 * dt * k1[0], v + 0.5 * dt * k1[1])
        k3 = f(q + 0.5 * dt * k2[0], v + 0.5 * dt * k2[1])
        k4 = f(q + dt * k3[0], v + dt * k3[1])
        v2, v3, v4 = v + 0.5 * dt * k1[1], v + 0.5 * dt * k2[1], v + dt * k3[1]
        return (
            q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
            dt / 6 * (v + 2 * v2 + 2 * v3 + v4),
        )


def _best_of(n: int, run):
    """The run with the smallest wall time of n (the others only differ by it)."""
    return min((run() for _ in range(n)), key=lambda r: r.wall_time)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="shorter runs (under a minute)")
    ap.add_argument("--json", help="write the results to this file")
    ns = ap.parse_args(argv)
    duration = 2.0 if ns.quick else 10.0
    robot = MobileManipulator.from_params()
    sc = paper_scenario().replace(**PAPER_LAW, duration=duration)
    names = [o.name for o in sc.obstacles]
    X_d = robot.output(sc.q_goal)
    run_scenario(sc.replace(duration=0.01), robot=robot, engine="compiled")  # compile / load the cache

    results = {}
    naive = simulate(robot, NaiveController(robot, sc), sc.q_start, None, duration, sc.dt, X_d=X_d,
                     obstacle_names=names, engine=NaiveEngine(robot))  # fmt: skip
    results["naive glue"] = naive
    results["pinocchio engine"] = run_scenario(sc, robot=robot, engine="pinocchio").result
    results["compiled loop"] = _best_of(3, lambda: run_scenario(sc, robot=robot, engine="compiled").result)
    rows, out = [], {}
    base = naive.wall_time / len(naive.t)
    for name, r in results.items():
        per_step = r.wall_time / len(r.t) * 1e6
        out[name] = {"steps": len(r.t), "wall_s": r.wall_time, "per_step_us": per_step,
                     "real_time_factor": r.t[-1] / r.wall_time, "vs_naive": base * 1e6 / per_step,
                     "max_dq_vs_pinocchio_engine": float(np.abs(r.q - results["pinocchio engine"].q[: len(r.q)]).max())}  # fmt: skip
        rows.append((name, len(r.t), f"{per_step:.1f}", f"{out[name]['real_time_factor']:.2f}x", f"{out[name]['vs_naive']:.2f}x",
                     f"{out[name]['max_dq_vs_pinocchio_engine']:.1e}"))  # fmt: skip
    # the default run (the guided planner, limits) and the field planner's (limits, detour) over their whole runs, on both engines
    for planner, label, key in (("guided", "default run (guided planner, limits)", "default law"),
                                ("field", "field planner (limits, detour)", "field planner")):  # fmt: skip
        full = paper_scenario().replace(planner=planner)
        full = full.replace(duration=2.0) if ns.quick else full
        default = {"pinocchio engine": run_scenario(full, robot=robot, engine="pinocchio").result}
        default["compiled loop"] = _best_of(3, lambda full=full: run_scenario(full, robot=robot, engine="compiled").result)
        for name, r in default.items():
            per_step = r.wall_time / len(r.t) * 1e6
            out[f"{key}, {name}"] = {"steps": len(r.t), "wall_s": r.wall_time, "per_step_us": per_step, "status": r.status,
                                     "real_time_factor": r.t[-1] / r.wall_time, "message": r.message}  # fmt: skip
            rows.append((f"{label}: {name}", len(r.t), f"{per_step:.1f}", f"{r.t[-1] / r.wall_time:.2f}x", "", r.status))
    import compiled_paper  # numba: loaded only for these rows

    att = build_controller(robot, sc.replace(obstacles=())).attractive
    n = int(round(duration / sc.dt))
    args = (sc.q_start, np.zeros(5), n, sc.dt, att.X_d, att.kp, att.kv, 0.03, 0.03, robot.look_ahead,
            robot.params.as_tuple(), True)  # fmt: skip
    compiled_paper.rollout(*args)
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        compiled_paper.rollout(*args)
        walls.append(time.perf_counter() - t0)
    wall = float(np.median(walls))
    out["compiled loop, no obstacles"] = {"steps": n + 1, "wall_s": wall, "per_step_us": wall / (n + 1) * 1e6, "real_time_factor": duration / wall}
    rows.append(("compiled loop (fast.rollout), no obstacles", n + 1, f"{wall / (n + 1) * 1e6:.1f}", f"{duration / wall:.2f}x", "", ""))
    try:
        import mujoco

        from mobman_pin.dynamics.mujoco import mujoco_model

        model = mujoco_model(description.default_urdf_path())
        data = mujoco.MjData(model)
        n = int(round(duration / sc.dt))
        walls = []
        for _ in range(3):
            mujoco.mj_resetData(model, data)
            data.qpos[:] = sc.q_start
            for _ in range(200):
                mujoco.mj_step(model, data)
            t0 = time.perf_counter()
            for _ in range(n):
                mujoco.mj_step(model, data)
            walls.append(time.perf_counter() - t0)
        wall = float(np.median(walls))
        out["mujoco bare model"] = {"steps": n, "wall_s": wall, "per_step_us": wall / n * 1e6, "real_time_factor": duration / wall}
        rows.append(("MuJoCo, bare model (no controller)", n, f"{wall / n * 1e6:.1f}", f"{duration / wall:.2f}x", "", ""))
        loop_step = out["default law, compiled loop"]["per_step_us"]
        out["loop_default_law_over_mujoco_bare_step"] = loop_step / (wall / n * 1e6)
        out["loop_field_planner_over_mujoco_bare_step"] = out["field planner, compiled loop"]["per_step_us"] / (wall / n * 1e6)
    except ImportError:
        pass
    print(f"the paper's scenario, {duration:g} s at dt = 1 ms, with obstacles")
    print(table(rows, ("engine", "steps", "per step [us]", "real time", "vs naive", "max |dq| vs pinocchio, or status")))

    # batch rollouts over every core
    workers = os.cpu_count() or 1
    sweep_duration = 1.0 if ns.quick else 5.0
    n_sweep = 4 * workers if ns.quick else 16 * workers
    batch_repeats = 1 if ns.quick else 5  # the median of these
    kps = np.linspace(1.0, 4.0, n_sweep)
    batch, rows = {}, []
    n_steps = int(round(sweep_duration / sc.dt))
    X_d_all = np.tile(att.X_d, (n_sweep, 1))
    Q0, V0 = np.tile(sc.q_start, (n_sweep, 1)), np.zeros((n_sweep, 5))
    p = robot.params.as_tuple()
    compiled_paper.rollout_batch(Q0[:2], V0[:2], 10, sc.dt, X_d_all[:2], kps[:2], kps[:2], 0.03, 0.03, robot.look_ahead, p, True)
    walls = []
    for _ in range(batch_repeats):
        t0 = time.perf_counter()
        compiled_paper.rollout_batch(Q0, V0, n_steps, sc.dt, X_d_all, kps, kps, 0.03, 0.03, robot.look_ahead, p, True)
        walls.append(time.perf_counter() - t0)
    wall = float(np.median(walls))
    steps = n_sweep * n_steps
    key = "without obstacles (numba prange over rollouts)"
    batch[key] = {"rollouts": n_sweep, "robot_steps": steps, "wall_s": wall, "wall_s_runs": walls, "robot_steps_per_s": steps / wall,
                  "threads": workers}  # fmt: skip
    rows.append((key, n_sweep, steps, f"{wall:.2f}", f"{steps / wall:.3g}"))
    from mobman_pin.engine import loop

    n_obs = 4 * workers if ns.quick else 16 * workers
    obs_sc = paper_scenario().replace(**PAPER_LAW)
    controller = build_controller(robot, obs_sc)
    kps_obs = np.linspace(1.0, 4.0, n_obs)
    loop.simulate_batch(controller, np.tile(obs_sc.q_start, (2, 1)), duration=0.01, dt=sc.dt)  # compile / load the cache
    walls = []
    for _ in range(batch_repeats):
        res = loop.simulate_batch(controller, np.tile(obs_sc.q_start, (n_obs, 1)), duration=sweep_duration, dt=sc.dt, kp=kps_obs,
                                  kv=kps_obs)  # fmt: skip
        walls.append(res.wall_time)
    wall = float(np.median(walls))
    steps = int((res.steps - 1).sum())
    key = "with obstacles (loop.simulate_batch, one nogil thread per core)"
    batch[key] = {"rollouts": n_obs, "robot_steps": steps, "wall_s": wall, "wall_s_runs": walls, "robot_steps_per_s": steps / wall,
                  "threads": workers}  # fmt: skip
    rows.append((key, n_obs, steps, f"{wall:.2f}", f"{steps / wall:.3g}"))
    print(f"\nbatch rollouts of a kp sweep on {workers} cores (median of {batch_repeats})")
    print(table(rows, ("rollouts", "count", "robot-steps", "wall [s]", "robot-steps/s")))
    write_json(ns.json, {"machine": machine(), "quick": ns.quick, "scenario": out, "batch": batch})
    return 0


if __name__ == "__main__":
    sys.exit(main())
