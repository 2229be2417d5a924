"""Outcomes of the shipped scenarios and of the paper's under each planner variant (not timings).

    python benchmarks/planning_outcomes.py [--json FILE] [--out DIR]

Runs every variant to its end on the local cores (a process pool) and prints a
markdown table: status, time, clearance, the largest |tau|/tau_max, range and
speed excess, the final heading and largest joint error. ``--out`` also draws the
top view of each robot's shipped scenario.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import machine, table  # noqa: E402

from mobman_pin import strict_json  # noqa: E402
from mobman_pin.control.potentials import Attractive  # noqa: E402
from mobman_pin.dynamics import robots  # noqa: E402, F401  (fast: loaded once here, before the workers fork)
from mobman_pin.pipeline import run_scenario  # noqa: E402
from mobman_pin.scenario import load_scenario, paper_scenario, shipped_scenario  # noqa: E402

CRITICAL = {"kv": Attractive.critical_damping(2.0)}
PAPER = {
    "default (limits, detour)": {},
    "--kv critical": CRITICAL,
    "--escape circulation": {"escape": "circulation"},
    "--escape circulation --kv critical": {"escape": "circulation", **CRITICAL},
    "--escape none": {"escape": "none"},
    "--repulsion paper": {"repulsion": "paper"},
    "--no-limits --escape none (the paper's law)": {"limits": False, "escape": "none"},
    "--no-limits --escape none --kv critical": {"limits": False, "escape": "none", **CRITICAL},
}
ROBOT = {"default": {}, "--escape none": {"escape": "none"}, "--no-limits --escape none": {"limits": False, "escape": "none"}}


def _one(job: tuple[str, str, str | None]) -> dict:
    robot, variant, out = job
    warnings.simplefilter("ignore")
    if robot == "paper":
        sc = paper_scenario().replace(**PAPER[variant])
    else:
        sc = load_scenario(shipped_scenario(robot)).replace(**ROBOT[variant])
    t0 = time.perf_counter()
    run = run_scenario(sc)
    wall = time.perf_counter() - t0
    s = run.result.summary()
    if out is not None and variant == "default":
        from mobman_pin import plots
        from mobman_pin.run import top_view_rows

        plots.top_view(run.result, sc.obstacles, Path(out) / f"top_view_{robot}.png", **top_view_rows(run))
    lim = s["limits"]
    cfg = s["final_configuration_error"] or {}
    return {
        "robot": robot, "variant": variant, "status": s["status"], "t_end_s": s["sim_time_s"],
        "task_error_m": s["final_task_error"], "min_clearance_m": min(s["min_clearance"].values()) if s["min_clearance"] else None,
        "max_torque_ratio": max(lim["max_torque_ratio"].values()) if lim["max_torque_ratio"] else None,
        "worst_joint": max(lim["max_torque_ratio"], key=lim["max_torque_ratio"].get) if lim["max_torque_ratio"] else None,
        "range_excess": max(lim["position_violations"].values(), default=0.0),
        "speed_excess": max(lim["velocity_violations"].values(), default=0.0),
        "heading_error_deg": cfg.get("heading_deg"), "max_joint_error": cfg.get("max_abs_joint"),
        "engine": run.engine_name, "wall_s": wall, "message": s["message"],
    }  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--json", type=Path, help="write the rows here")
    p.add_argument("--out", type=Path, help="draw the robots' top views here")
    ns = p.parse_args(argv)
    if ns.out:
        ns.out.mkdir(parents=True, exist_ok=True)
    out = str(ns.out) if ns.out else None
    jobs = [("paper", v, out) for v in PAPER]
    jobs += [(r, v, out) for r, ok in robots.available().items() if ok and r != "paper" for v in ROBOT]
    with ProcessPoolExecutor(max_workers=2) as pool:
        rows = list(pool.map(_one, jobs))
    header = ("robot", "variant", "status", "t end [s]", "min clearance [m]", "max |tau|/tau_max", "range / speed excess", "heading err [deg]", "max joint err")
    body = [
        (r["robot"], r["variant"], r["status"], f"{r['t_end_s']:.2f}", f"{r['min_clearance_m']:.3f}",
         f"{r['max_torque_ratio']:.2f} ({r['worst_joint']})", f"{r['range_excess']:.1e} / {r['speed_excess']:.1e}",
         f"{r['heading_error_deg']:.1f}", f"{r['max_joint_error']:.2f}")
        for r in rows
    ]  # fmt: skip
    print(table(body, header))
    print("\n| " + " | ".join(header) + " |\n|" + "---|" * len(header))
    for b in body:
        print("| " + " | ".join(b) + " |")
    if ns.json:
        ns.json.write_text(strict_json.dumps({"machine": machine(), "rows": rows}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
