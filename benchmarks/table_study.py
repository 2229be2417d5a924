"""Manipulation scenes: a target over a table, pillars on the way, the base placed by the planner; how many are reached.

Each seed's scene (:func:`mobman_pin.sweep.tables.table_scene`) runs on the compiled engine from its end-effector
goal: placed (:func:`mobman_pin.planner.placement.place`), routed and parked by the guided planner. A scene is
reached when the run converged with the frame within the goal's tolerance; refused when the placement proved
there is no free, routable configuration (UnreachableError); otherwise it ends in its status (local minimum,
collision, ...), each counted.

    python benchmarks/table_study.py [--scenes 48] [--first 0] [--robot paper] [--json FILE] [--out DIR]
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine, write_json  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=48, help="how many scenes (default 48)")
    ap.add_argument("--first", type=int, default=0, help="the first seed (default 0): seeds first .. first + N - 1")
    ap.add_argument("--robot", default="paper", help="a named robot (default paper)")
    ap.add_argument("--json", type=Path, help="write the results here")
    ap.add_argument("--out", type=Path, help="a folder for a top view of the first scene of each outcome (table_<outcome>.png)")
    ns = ap.parse_args(argv)
    if not 1 <= ns.scenes <= 100_000:
        ap.error(f"--scenes {ns.scenes}: expected 1 to 100000")
    warnings.simplefilter("ignore")  # the named robots' inertia warnings
    from mobman_pin import plots
    from mobman_pin.exceptions import UnreachableError
    from mobman_pin.pipeline import run_scenario
    from mobman_pin.scenario import build_robot
    from mobman_pin.sweep.tables import TableSpec, table_scene

    spec = TableSpec(robot=ns.robot)
    robot = None
    counts: collections.Counter[str] = collections.Counter()
    rows = []
    start = time.perf_counter()
    if not 0 <= ns.first <= 2**62:
        ap.error(f"--first {ns.first}: expected 0 to 2**62")
    for seed in range(ns.first, ns.first + ns.scenes):
        scene = table_scene(seed, spec)
        robot = build_robot(scene.scenario) if robot is None else robot
        try:
            run = run_scenario(scene.scenario, robot=robot, engine="compiled")
        except UnreachableError as exc:
            counts["refused"] += 1
            rows.append({"seed": seed, "outcome": "refused", "message": str(exc)})
            continue
        err = run.final_ee_error
        assert err is not None
        reached = run.result.status == "converged" and err[0] <= scene.scenario.ee_goal.position_tolerance
        outcome = "reached" if reached else run.result.status
        counts[outcome] += 1
        if ns.out is not None and counts[outcome] == 1:  # the first of its class: a picture of it
            ns.out.mkdir(parents=True, exist_ok=True)
            rows_ = run.path_rows
            plots.top_view(run.result, scene.scenario.obstacles, ns.out / f"table_{outcome.replace(' ', '_')}.png", ee_row=rows_[0],
                           base_row=rows_[1], title=f"{ns.robot}, table scene {seed}: {outcome}")  # fmt: skip
        rows.append({"seed": seed, "outcome": outcome, "message": run.result.message, "ee_error_m": err[0]})
    seconds = time.perf_counter() - start
    placed = ns.scenes - counts["refused"]
    print(f"{ns.robot}: {ns.scenes} table scenes in {seconds:.1f} s: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    if placed:
        print(f"reached {counts['reached']} of the {placed} with a placement ({100 * counts['reached'] / placed:.0f} %)")
    write_json(str(ns.json) if ns.json else None, {"machine": machine(), "robot": ns.robot, "first": ns.first, "scenes": ns.scenes, "counts": dict(counts),
                                                   "seconds": seconds, "rows": rows})  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
