"""The named robots: sizes, wheel geometry and the cost of their reduced dynamics on each engine.

For each installed named robot (mobman_pin.dynamics.robots): nq, nv, Pinocchio's own nv
(wheels as bodies), the wheel radius R and half track D read from the URDF,
and, measured in the same process:

* ``forward_dynamics`` (the checked API) and the naive glue (crba + nle, E^T M E, solve);
* Pinocchio's own three calls (crba, rnea, computeGeneralizedGravity) from Python, without glue;
* the compiled tree kernels (``engine.rigid``: Mbar, Vbar, Gbar) in a numba loop over the
  same recorded states, so that no Python dispatch is timed; with the paper robot's
  closed forms (``engine.closed_forms.reduced_into``) beside them.

    python benchmarks/bench_robots.py [--quick] [--json FILE]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import machine, per_call, table, write_json  # noqa: E402
from bench_dynamics import naive_reduced_step  # noqa: E402

from mobman_pin.dynamics import robots  # noqa: E402
from mobman_pin.engine import closed_forms, rigid, tree  # noqa: E402
from mobman_pin.jit import jit  # noqa: E402


@jit
def _tree_loop(Q, V, T, W, Mbar, Vbar, Gbar):
    total = 0.0
    for i in range(Q.shape[0]):
        rigid.forward_into(Q[i], V[i], T, W)
        rigid.reduced_dynamics_into(T, W, V[i], Mbar, Vbar, Gbar)
        total += Mbar[0, 0] + Vbar[0] + Gbar[0]
    return total


@jit
def _closed_loop(Q, V, p, Mbar, Vbar, Gbar):
    total = 0.0
    for i in range(Q.shape[0]):
        closed_forms.reduced_into(Q[i], V[i], p, Mbar, Vbar, Gbar)
        total += Mbar[0, 0] + Vbar[0] + Gbar[0]
    return total


def _in_loop(fn, n: int, repeats: int) -> float:
    """Median time per state [us] of a compiled loop over n states."""
    fn()
    runs = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        runs.append((time.perf_counter() - t) / n * 1e6)
    return float(np.median(runs))


def _states(r, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    lo = np.where(np.isfinite(r.joint_lower), r.joint_lower, -np.pi)
    hi = np.where(np.isfinite(r.joint_upper), r.joint_upper, np.pi)
    Q = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-np.pi, np.pi, n), rng.uniform(lo, hi, (n, len(lo)))])
    return np.ascontiguousarray(Q), rng.normal(0.0, 1.0, (n, r.nv))


def _pinocchio_calls(r, qm, vm, am) -> None:
    pin.crba(r.model, r.data, qm)
    pin.rnea(r.model, r.data, qm, vm, am)
    pin.computeGeneralizedGravity(r.model, r.data, qm)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer calls and runs")
    ap.add_argument("--json", help="write the results to this file")
    ns = ap.parse_args(argv)
    n, repeats = (200, 5) if ns.quick else (2000, 9)
    rows = []
    for name, installed in robots.available().items():
        if not installed:
            print(f"{name}: not installed ({robots.spec(name).install})")
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = robots.load(name)
        q, v, tau = robots.home(r), np.full(r.nv, 0.1), np.full(r.nv, 0.1)
        api = per_call(lambda: r.forward_dynamics(q, v, tau), n, repeats)
        naive = per_call(lambda: naive_reduced_step(r, q, v, tau), n, repeats)
        qm, vm = r.model_configuration(q), r.velocity_map(q) @ v
        am = r.velocity_map_dot(q, v) @ v
        pin_calls = per_call(lambda: _pinocchio_calls(r, qm, vm, am), n, repeats)  # noqa: B023
        Q, V = _states(r, 10 * n, np.random.default_rng(0))
        T = tree.pack_tree(r)
        W, Mb, Vb, Gb = rigid.new_work(T), np.zeros((r.nv, r.nv)), np.zeros(r.nv), np.zeros(r.nv)
        kernels_us = _in_loop(lambda: _tree_loop(Q, V, T, W, Mb, Vb, Gb), len(Q), repeats)  # noqa: B023
        closed_us = None
        if r.params is not None:
            p = np.asarray(r.params.as_tuple(), dtype=float)
            closed_us = _in_loop(lambda: _closed_loop(Q, V, p, Mb, Vb, Gb), len(Q), repeats)  # noqa: B023
        rows.append({
            "robot": name, "nq": r.nq, "nv": r.nv, "pinocchio_nv": r.model.nv, "R_m": r.drive.R, "D_m": r.drive.D,
            "look_ahead_m": r.look_ahead, "locked": len(r.locked_joints),
            "forward_dynamics_us": api["median_us"], "naive_glue_us": naive["median_us"],
            "pinocchio_calls_us": pin_calls["median_us"], "tree_kernels_us": kernels_us, "closed_forms_us": closed_us,
        })  # fmt: skip
    print(table([(r["robot"], r["nq"], r["nv"], r["pinocchio_nv"], f"{r['R_m']:.4f}", f"{r['D_m']:.4f}", f"{r['look_ahead_m']:.3f}",
                  r["locked"], f"{r['forward_dynamics_us']:.1f}", f"{r['naive_glue_us']:.1f}", f"{r['pinocchio_calls_us']:.2f}",
                  f"{r['tree_kernels_us']:.2f}", "-" if r["closed_forms_us"] is None else f"{r['closed_forms_us']:.2f}") for r in rows],
                ("robot", "nq", "nv", "pin nv", "R [m]", "D [m]", "L [m]", "locked", "forward_dynamics [us]", "naive glue [us]",
                 "pinocchio calls [us]", "tree kernels [us]", "closed forms [us]")))  # fmt: skip
    write_json(ns.json, {"machine": machine(), "robots": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
