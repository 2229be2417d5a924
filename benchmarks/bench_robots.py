"""The named robots: sizes, wheel geometry and the cost of one forward_dynamics call.

For each installed named robot (mobman_pin.dynamics.robots): nq, nv, Pinocchio's own nv
(wheels as bodies), the wheel radius R and half track D read from the URDF,
and the median time of ``forward_dynamics`` (checked API) against the naive
glue (crba + nle, E^T M E, solve) measured in the same process.

    python benchmarks/bench_robots.py [--quick] [--json FILE]
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import machine, per_call, table, write_json  # noqa: E402
from bench_dynamics import naive_reduced_step  # noqa: E402

from mobman_pin.dynamics import robots  # noqa: E402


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
        rows.append({
            "robot": name, "nq": r.nq, "nv": r.nv, "pinocchio_nv": r.model.nv, "R_m": r.drive.R, "D_m": r.drive.D,
            "look_ahead_m": r.look_ahead, "locked": len(r.locked_joints),
            "forward_dynamics_us": api["median_us"], "naive_glue_us": naive["median_us"],
        })  # fmt: skip
    print(table([(r["robot"], r["nq"], r["nv"], r["pinocchio_nv"], f"{r['R_m']:.4f}", f"{r['D_m']:.4f}", f"{r['look_ahead_m']:.3f}",
                  r["locked"], f"{r['forward_dynamics_us']:.1f}", f"{r['naive_glue_us']:.1f}") for r in rows],
                ("robot", "nq", "nv", "pin nv", "R [m]", "D [m]", "L [m]", "locked", "forward_dynamics [us]", "naive glue [us]")))  # fmt: skip
    write_json(ns.json, {"machine": machine(), "robots": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
