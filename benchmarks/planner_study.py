"""Issue 20's study: how often each planner brings each robot to its goal configuration, within its limits.

    python benchmarks/planner_study.py --out study/planner --json benchmarks/results/planner_study.json --figures docs

Random scenes (``mobman_pin.sweep.scenes``: densities 0.05 / 0.15 / 0.3 per m^2, a quarter of the obstacles
known only from a partial scan, the package's default law within the URDF's limits; 30 s per run for the
paper robot, 45 s for the named robots, whose joints are slower), on the compiled engine:

* the paper robot, 1002 scenes per planner (334 per density): ``guided`` (the default) and ``field`` (the paper's field with
  today's detour escape);
* TIAGo, Stretch and Albert, 102 scenes each (34 per density) under ``guided``.

**Success** is the goal configuration at the end (``configuration_reached``: tasks within 1 cm, P 2 cm,
heading 2 deg, every joint 0.05) with no effort, range or speed limit exceeded. ``unreachable`` scenes
(the route planner's proof that no way exists) are counted apart. Every other run is a failure, and is
classified by where it ended (:func:`classify`); one scene of each class is drawn from above.

The time to the goal is set against a straight-line bound: the start-to-goal distance of P at the
base's top speed (the task speed limit of 0.5 m/s its base point is servoed within).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import pandas as pd

from mobman_pin import strict_json
from mobman_pin.sweep import SceneSpec, run_sweep
from mobman_pin.sweep.report import wilson
from mobman_pin.sweep.variants import Variant

DENSITIES = (0.05, 0.15, 0.3)
#: (robot, planner, scenes, seconds per run): the named robots' joints are slower (TIAGo's torso 0.07 m/s)
RUNS = (("paper", "guided", 1002, 30.0), ("paper", "field", 1002, 30.0), ("tiago", "guided", 102, 45.0), ("stretch", "guided", 102, 45.0),
        ("albert", "guided", 102, 45.0))  # fmt: skip
CLASSES = ("unreachable", "collision", "diverged", "over a limit", "parking", "arm short of its goal", "stalled en route", "error")


def within_limits(rows: pd.DataFrame) -> pd.Series:
    """No effort limit exceeded (the QP keeps |tau| <= tau_max), no range or speed violated."""
    ratio = rows["peak_tau_ratio"].fillna(0.0)
    return (ratio <= 1.0 + 1e-9) & (rows["range_violation"] <= 1e-9) & (rows["speed_violation"] <= 1e-9)


def classify(row: pd.Series) -> str:
    """A failure's class, from where the run ended (see the module doc)."""
    if row["status"] in ("unreachable", "collision", "diverged", "error"):
        return str(row["status"])
    if row["configuration_reached"]:
        return "over a limit"
    pos = row["final_position_error"]
    if pos <= 0.3 and abs(row["final_heading_error"]) > 2.0:
        return "parking"  # at the goal, the pose not reached
    if pos <= 0.3:
        return "arm short of its goal"  # the base parked, a joint held off its goal (an obstacle, a limit)
    return "stalled en route"


def _bound(robot: str) -> float:  # noqa: ARG001 - the same for every robot today
    """The base's top speed [m/s]: the task speed limit its base point is servoed within (the URDFs give the wheels none)."""
    from mobman_pin.control.limits import Limits

    return float(Limits().task_speed)


def study(out: Path, scale: float) -> pd.DataFrame:
    frames = []
    for robot, planner, scenes, duration in RUNS:
        n = max(3, int(round(scenes * scale)))
        n -= n % len(DENSITIES)
        start = time.perf_counter()
        res = run_sweep(scenes=n, out=out / f"{robot}-{planner}", spec=SceneSpec(robot=robot, duration=duration), densities=DENSITIES,
                        variants=(Variant(planner=planner, limits=True),))  # fmt: skip
        rows = res.rows.copy()
        rows["robot"], rows["planner"] = robot, planner
        rows["top_speed"], rows["duration"] = _bound(robot), duration
        frames.append(rows)
        print(f"{robot} {planner}: {len(rows)} runs in {time.perf_counter() - start:.0f} s", file=sys.stderr, flush=True)
    rows = pd.concat(frames, ignore_index=True)
    rows["success"] = rows["configuration_reached"].astype(bool) & within_limits(rows) & (rows["status"] == "converged")
    rows["class"] = [("" if s else classify(r)) for s, (_, r) in zip(rows["success"], rows.iterrows(), strict=True)]
    return rows


def tables(rows: pd.DataFrame) -> dict:
    out: dict = {"groups": []}
    for (robot, planner, density), g in rows.groupby(["robot", "planner", "density"], sort=False):
        reachable = g[g["status"] != "unreachable"]
        k, n = int(reachable["success"].sum()), len(reachable)
        lo, hi = wilson(k, n)
        ok = reachable[reachable["success"]]
        bound = ok["distance"] / ok["top_speed"]
        out["groups"].append({
            "robot": robot, "planner": planner, "density": float(density), "scenes": len(g), "unreachable": int((g["status"] == "unreachable").sum()),
            "success": k / n if n else math.nan, "wilson_95": [lo, hi], "collisions": int((g["status"] == "collision").sum()),
            "diverged": int((g["status"] == "diverged").sum()),
            "median_time_to_goal_s": float(ok["t_end"].median()) if len(ok) else math.nan,
            "median_time_over_straight_line_bound": float((ok["t_end"] / bound).median()) if len(ok) else math.nan,
            "failures": {c: int((reachable["class"] == c).sum()) for c in CLASSES if int((reachable["class"] == c).sum())},
        })  # fmt: skip
    for (robot, planner), g in rows.groupby(["robot", "planner"], sort=False):
        reachable = g[g["status"] != "unreachable"]
        k, n = int(reachable["success"].sum()), len(reachable)
        out.setdefault("overall", []).append({"robot": robot, "planner": planner, "scenes": len(g), "success": k / n, "wilson_95": list(wilson(k, n)),
                                              "unreachable": int((g["status"] == "unreachable").sum()),
                                              "collisions": int((g["status"] == "collision").sum()),
                                              "diverged": int((g["status"] == "diverged").sum())})  # fmt: skip
    return out


def readme_table(result: dict) -> str:
    """The README's study table from the JSON: success per robot, planner and density, with Wilson intervals."""
    head = ["| robot | planner | density [1/m^2] | scenes | reach the goal configuration (95 % Wilson) | unreachable | collide | diverge | time / straight-line bound |",
            "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    lines = []
    for g in result["groups"]:
        lo, hi = g["wilson_95"]
        ratio = g["median_time_over_straight_line_bound"]
        lines.append(f"| {g['robot']} | {g['planner']} | {g['density']:g} | {g['scenes']} | {100 * g['success']:.1f} % ({100 * lo:.1f}-{100 * hi:.1f}) "
                     f"| {g['unreachable']} | {g['collisions']} | {g['diverged']} | {'-' if ratio is None or ratio != ratio else f'{ratio:.1f}'} |")  # fmt: skip
    return "\n".join(head + lines)


def draw_classes(rows: pd.DataFrame, folder: Path) -> dict:
    """One top view per failure class of the guided planner: the first scene of the class, run again."""
    from mobman_pin import plots
    from mobman_pin.pipeline import run_scenario
    from mobman_pin.sweep.scenes import random_scene

    drawn = {}
    failed = rows[(rows["planner"] == "guided") & (rows["class"] != "") & ~rows["status"].isin(["unreachable", "error"])]
    for cls, g in failed.groupby("class", sort=False):
        r = g.iloc[0]
        spec = SceneSpec(robot=r["robot"], duration=float(r["duration"]), density=float(r["density"]))
        sc = random_scene(int(r["seed"]), spec).scenario
        run = run_scenario(sc)
        path = folder / f"study_failure_{str(cls).replace(' ', '_')}.png"
        ee, base = run.path_rows
        plots.top_view(run.result, sc.obstacles, path, ee_row=ee, base_row=base,
                       title=f"{cls}: {r['robot']}, seed {int(r['seed'])}, density {r['density']:g} ({run.result.status})")  # fmt: skip
        drawn[str(cls)] = {"figure": str(path), "robot": r["robot"], "seed": int(r["seed"]), "density": float(r["density"]),
                           "message": run.result.message}  # fmt: skip
    return drawn


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("study/planner"), help="the sweeps' folders (resumable)")
    p.add_argument("--json", type=Path, help="write the tables here")
    p.add_argument("--figures", type=Path, help="write one top view per failure class here")
    p.add_argument("--scale", type=float, default=1.0, help="scenes as a fraction of the study's (a smoke run: 0.01)")
    ns = p.parse_args(argv)
    start = time.perf_counter()
    rows = study(ns.out, ns.scale)
    result = tables(rows)
    result["wall_time_s"] = time.perf_counter() - start
    result["command"] = "python benchmarks/planner_study.py " + " ".join(argv if argv is not None else sys.argv[1:])
    if ns.figures is not None:
        ns.figures.mkdir(parents=True, exist_ok=True)
        result["failure_figures"] = draw_classes(rows, ns.figures)
    for o in result["overall"]:
        lo, hi = o["wilson_95"]
        print(f"{o['robot']:8s} {o['planner']:7s} {o['scenes']:5d} scenes: {100 * o['success']:5.1f} % ({100 * lo:.1f}-{100 * hi:.1f}) "
              f"reach the goal configuration within the limits; unreachable {o['unreachable']}, collisions {o['collisions']}, "
              f"diverged {o['diverged']}")  # fmt: skip
    print(readme_table(result))
    if ns.json is not None:
        ns.json.write_text(strict_json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
