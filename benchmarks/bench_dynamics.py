"""Analytic closed forms against Pinocchio's CRBA/RNEA (and MuJoCo on the same URDF).

For M, V + G, the reduced step (v' from q, v, tau) and the task-space terms:
the median time per call and its spread over repeated runs, and the largest
difference from Pinocchio over sample states. Then the batch throughput
(states per second) of a loop of Pinocchio calls against the compiled closed
form, for N = 1 to 1e5 states.

    python benchmarks/bench_dynamics.py [--quick] [--json FILE]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine, per_call, table, write_json  # noqa: E402

from mobman_pin import ClosedFormModel, MobileManipulator
from mobman_pin.dynamics import description  # noqa: E402
from mobman_pin.verify import random_state  # noqa: E402


def naive_reduced_terms(robot: MobileManipulator, q, v):
    """The textbook glue for eq. 7's terms: crba, nle and the gravity, then the products with E (Mbar, Vbar, Gbar)."""
    qm, E = robot.model_configuration(q), robot.velocity_map(q)
    M = pin.crba(robot.model, robot.data, qm)
    M = np.triu(M) + np.triu(M, 1).T
    G = pin.computeGeneralizedGravity(robot.model, robot.data, qm)
    h = pin.nonLinearEffects(robot.model, robot.data, qm, E @ v)
    a = robot.velocity_map_dot(q, v) @ v
    return E.T @ M @ E, E.T @ (h - G + M @ a), E.T @ G


def _skew(p):
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def naive_task_space(robot: MobileManipulator, q, v):
    """The textbook glue for eq. 8: frame Jacobians and their time variation, E products, the reduced terms, a solve."""
    model, data = robot.model, robot.data
    qm, E = robot.model_configuration(q), robot.velocity_map(q)
    vm = E @ v
    pin.computeJointJacobiansTimeVariation(model, data, qm, vm)
    pin.updateFramePlacements(model, data)
    rows, drows = [], []
    for fid, n in ((robot.ee_frame_id, 3), (robot.look_ahead_frame_id, 2)):
        Jw = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.WORLD)
        dJw = pin.getFrameJacobianTimeVariation(model, data, fid, pin.ReferenceFrame.WORLD)
        dJw[:, :2] = 0.0  # Pinocchio 4.1's spurious root term (see MobileManipulator.output_kinematics_unchecked)
        p = data.oMf[fid].translation
        Jp = Jw[:3] - _skew(p) @ Jw[3:]
        rows.append(Jp[:n])
        drows.append((dJw[:3] - _skew(Jp @ vm) @ Jw[3:] - _skew(p) @ dJw[3:])[:n])
    Jm, dJm = np.vstack(rows), np.vstack(drows)
    J, Jdot = Jm @ E, dJm @ E + Jm @ robot.velocity_map_dot(q, v)
    np.linalg.svd(J, compute_uv=False)  # the singularity check
    Mbar, Vbar, _ = naive_reduced_terms(robot, q, v)
    M = np.linalg.solve(J.T, Mbar.T).T
    return M, Vbar - M @ (Jdot @ v)


def naive_reduced_step(robot: MobileManipulator, q, v, tau):
    """The textbook glue: crba + nle, E^T M E, np.linalg.solve (with Edot v through M).

    E = velocity_map(q) is S(q) with the wheel rates added (the wheels are bodies).
    """
    qm, E = robot.model_configuration(q), robot.velocity_map(q)
    M = pin.crba(robot.model, robot.data, qm)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(robot.model, robot.data, qm, E @ v)
    a = robot.velocity_map_dot(q, v) @ v
    return np.linalg.solve(E.T @ M @ E, tau - E.T @ (h + M @ a))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer calls and runs (under a minute)")
    ap.add_argument("--json", help="write the results to this file")
    ns = ap.parse_args(argv)
    n, repeats = (300, 5) if ns.quick else (3000, 9)
    n_states = 50 if ns.quick else 500

    robot = MobileManipulator.from_params()
    cf = ClosedFormModel(robot.params)
    p = cf.p
    rng = np.random.default_rng(1)
    states = [random_state(rng) for _ in range(n_states)]
    q, v, tau = states[0]
    qd = robot.S(q) @ v
    model, data = robot.model, robot.data
    qm, vm = robot.model_configuration(q), robot.velocity_map(q) @ v  # Pinocchio's own coordinates

    try:
        from mobman_pin.engine import closed_forms as fast
    except Exception:  # numba missing
        fast = None
    try:
        import mujoco

        from mobman_pin.dynamics.mujoco import mujoco_model

        mj_model = mujoco_model(description.default_urdf_path())
        mj_data = mujoco.MjData(mj_model)
    except ImportError:
        mujoco = None

    # name -> (term, callable(q, v, tau) -> value comparable with the Pinocchio API, call for timing)
    impl: dict[str, tuple[str, object, object]] = {
        "pinocchio crba": ("M", None, lambda: pin.crba(model, data, qm)),
        "pinocchio rnea": ("V+G", None, lambda: pin.rnea(model, data, qm, vm, vm)),
        "pinocchio nonLinearEffects": ("V+G", None, lambda: pin.nonLinearEffects(model, data, qm, vm)),
        "pinocchio aba": ("full v'", None, lambda: pin.aba(model, data, qm, vm, vm)),
        "API mass_matrix": ("M", lambda q, v, t: robot.mass_matrix(q), lambda: robot.mass_matrix(q)),
        "API nonlinear_effects": ("V+G", lambda q, v, t: robot.nonlinear_effects(q, robot.S(q) @ v), lambda: robot.nonlinear_effects(q, qd)),
        "naive glue reduced step": ("v'", lambda q, v, t: naive_reduced_step(robot, q, v, t), lambda: naive_reduced_step(robot, q, v, tau)),
        "API forward_dynamics": ("v'", lambda q, v, t: robot.forward_dynamics(q, v, t), lambda: robot.forward_dynamics(q, v, tau)),
        "naive glue reduced terms": ("Vbar", lambda q, v, t: naive_reduced_terms(robot, q, v)[1], lambda: naive_reduced_terms(robot, q, v)),
        "API reduced_dynamics": ("Vbar", lambda q, v, t: robot.reduced_dynamics(q, v).Vbar, lambda: robot.reduced_dynamics(q, v)),
        "naive glue task space": ("task M", lambda q, v, t: naive_task_space(robot, q, v)[0], lambda: naive_task_space(robot, q, v)),
        "API task_space_dynamics": ("task M", lambda q, v, t: robot.task_space_dynamics(q, v).M, lambda: robot.task_space_dynamics(q, v)),
        "closed form (Python) M": ("M", lambda q, v, t: cf.mass_matrix(q), lambda: cf.mass_matrix(q)),
        "closed form (Python) V+G": ("V+G", lambda q, v, t: cf.nonlinear_effects(q, cf.S(q) @ v), lambda: cf.nonlinear_effects(q, qd)),
        "closed form (Python) v'": ("v'", lambda q, v, t: cf.forward_dynamics(q, v, t), lambda: cf.forward_dynamics(q, v, tau)),
        "closed form (Python) task space": ("task M", lambda q, v, t: cf.task_space_dynamics(q, v).M, lambda: cf.task_space_dynamics(q, v)),
    }
    if fast is not None:
        impl.update({
            "closed form (numba) M": ("M", lambda q, v, t: fast.mass_matrix(q, p), lambda: fast.mass_matrix(q, p)),
            "closed form (numba) V+G": ("V+G", lambda q, v, t: fast.coriolis(q, cf.S(q) @ v, p) + fast.gravity(q, p), lambda: (fast.coriolis(q, qd, p), fast.gravity(q, p))),
            "closed form (numba) v'": ("v'", lambda q, v, t: fast.forward_dynamics(q, v, t, p), lambda: fast.forward_dynamics(q, v, tau, p)),
            "closed form (numba) task space": ("task M", lambda q, v, t: fast.task_space(q, v, p, robot.look_ahead)[0], lambda: fast.task_space(q, v, p, robot.look_ahead)),
            "closed form (numba) RK4 step": ("RK4", None, lambda: fast.rk4_step(q, v, tau, 1e-3, p)),
        })  # fmt: skip
    if mujoco is not None:
        Mm = np.zeros((6, 6))

        def mj_M(q, v, t):
            mj_data.qpos[:], mj_data.qvel[:] = q, 0.0
            mujoco.mj_forward(mj_model, mj_data)
            mujoco.mj_fullM(mj_model, mj_data, Mm)
            return Mm.copy()

        def mj_h(q, v, t):
            mj_data.qpos[:], mj_data.qvel[:] = q, robot.S(q) @ v
            mujoco.mj_forward(mj_model, mj_data)
            return mj_data.qfrc_bias.copy()

        mj_data.qpos[:], mj_data.qvel[:] = q, qd
        impl.update({
            "MuJoCo mj_forward (M, V+G)": ("M", mj_M, lambda: mujoco.mj_forward(mj_model, mj_data)),
            "MuJoCo mj_forward bias": ("V+G", mj_h, lambda: mujoco.mj_forward(mj_model, mj_data)),
            "MuJoCo mj_step (RK4)": ("RK4", None, lambda: mujoco.mj_step(mj_model, mj_data)),
        })  # fmt: skip

    reference = {
        "M": lambda q, v, t: robot.mass_matrix(q),
        "V+G": lambda q, v, t: robot.nonlinear_effects(q, robot.S(q) @ v),
        "v'": lambda q, v, t: robot.forward_dynamics(q, v, t),
        "task M": lambda q, v, t: robot.task_space_dynamics(q, v).M,
        "Vbar": lambda q, v, t: robot.reduced_dynamics_unchecked(q, v).Vbar,
    }
    results, rows = {}, []
    base = base_terms = base_task = None
    for name, (term, value, call) in impl.items():
        timing = per_call(call, n, repeats)
        err = None
        if value is not None and term in reference:
            err = 0.0
            for qq, vv, tt in states:
                if term == "task M" and np.linalg.svd(robot.output_jacobian(qq), compute_uv=False)[-1] < 1e-3:
                    continue
                a, b = np.asarray(value(qq, vv, tt)), reference[term](qq, vv, tt)
                err = max(err, float(np.max(np.abs(a - b)) / np.max(np.abs(b))))
        if name == "naive glue reduced step":
            base = timing["median_us"]
        if name == "naive glue reduced terms":
            base_terms = timing["median_us"]
        if name == "naive glue task space":
            base_task = timing["median_us"]
        results[name] = {"term": term, **timing, "max_rel_diff_vs_pinocchio": err}
    for name, r in results.items():
        ratio = f"{base / r['median_us']:.2f}x" if base and r["term"] == "v'" else ""
        ratio = f"{base_terms / r['median_us']:.2f}x" if base_terms and r["term"] == "Vbar" else ratio
        ratio = f"{base_task / r['median_us']:.2f}x" if base_task and r["term"] == "task M" else ratio
        err = "-" if r["max_rel_diff_vs_pinocchio"] is None else f"{r['max_rel_diff_vs_pinocchio']:.1e}"
        rows.append((name, r["term"], f"{r['median_us']:.2f}", f"{r['iqr_us']:.2f}", err, ratio))
    print(f"per call, median of {repeats} runs x {n} calls; differences over {n_states} random states")
    print(table(rows, ("implementation", "term", "median [us]", "IQR [us]", "max rel diff", "vs naive glue")))

    # batch throughput
    batch = {}
    sizes = [1, 10, 100, 1000] + ([] if ns.quick else [10_000, 100_000])
    rows = []
    for N in sizes:
        Q = np.array([random_state(rng)[0] for _ in range(N)])
        V, T = rng.normal(size=(N, 5)), rng.normal(size=(N, 5))
        reps = 3 if N >= 10_000 else 5

        def loop():
            for i in range(N):
                robot.forward_dynamics(Q[i], V[i], T[i])

        def loop_naive():
            for i in range(N):
                naive_reduced_step(robot, Q[i], V[i], T[i])

        entry = {}
        for label, fn in (("pinocchio API loop", loop), ("API forward_dynamics_batch", lambda: robot.forward_dynamics_batch(Q, V, T)),
                          ("naive glue loop", loop_naive)) + (  # fmt: skip
            (("numba batch (all cores)", lambda: fast.forward_dynamics_batch(Q, V, T, p)),) if fast is not None else ()
        ):
            if N >= 100_000 and label not in ("numba batch (all cores)",):
                t = per_call(fn, 1, 1)  # one run: a loop of 1e5 Python calls takes seconds
            else:
                t = per_call(fn, 1, reps)
            entry[label] = N / (t["median_us"] * 1e-6)
        batch[N] = entry
        rows.append((N, *(f"{entry[k]:.3g}" for k in entry)))
    print("\nbatch throughput of v' [states/s]")
    print(table(rows, ("N", *batch[sizes[0]].keys())))
    write_json(ns.json, {"machine": machine(), "quick": ns.quick, "per_call": results, "batch_states_per_s": batch})
    return 0


if __name__ == "__main__":
    sys.exit(main())
