"""The README's planner study, from the rows of sweeps: rates, where local minima happen, what limits cost.

    python -m mobman_pin.sweep --scenes 1000 --out study/main
    python -m mobman_pin.sweep --scenes 100 --duration 30 --out study/limits --vary escape=detour --set limits=true
    python benchmarks/study_report.py study/main [study/limits] --json benchmarks/results/study.json --png docs/study_success_vs_density.png

The second sweep runs the same first scenes (scene i has seed i in both) under the package's default
law (within the URDF's limits, the detour escape; 30 s, since that law is slower), on the Pinocchio
engine (about 1x real time: hence 100 scenes); the report compares it with the unlimited whole-body
kv = 2 variant of the first on the scenes both hold.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from mobman_pin import strict_json
from mobman_pin.sweep.report import markdown, summary, wilson


def _kind(name: str) -> str:
    """'ball 3 (scanned)' -> 'ball (scanned)'; '' -> 'none'."""
    if not name:
        return "none"
    base = re.sub(r" \d+", "", name)
    return base


def minima(rows: pd.DataFrame) -> dict:
    """Where the local minima of each variant end: the nearest obstacle's kind, how far along, how near the goal."""
    out = {}
    for label, g in rows.groupby("label", sort=False):
        lm = g[g["status"] == "local minimum"]
        if not len(lm):
            continue
        kinds = lm["nearest_obstacle"].map(_kind).value_counts(normalize=True).round(3).to_dict()
        near_goal = float((lm["final_task_error"] < 0.1).mean())
        out[label] = {
            "n": int(len(lm)),
            "nearest_obstacle_kind": kinds,
            "within_0.1_m_of_goal": near_goal,
            "median_progress": float(lm["progress"].median()),
            "median_end_clearance_m": float(lm["end_clearance"].median()),
            "median_final_task_error_m": float(lm["final_task_error"].median()),
        }
    return out


def limits_cost(main: pd.DataFrame, limited: pd.DataFrame) -> dict:
    """Each limited variant against the unlimited whole-body kv = 2 runs of the same scenes."""
    ref = main[(main["repulsion"] == "whole-body") & np.isclose(main["kv"], 2.0)]
    out = {}
    for label, g in limited.groupby("label", sort=False):
        both = ref.merge(g, on="scene", suffixes=("_free", "_lim"))
        n = len(both)
        conv_free = int((both["status_free"] == "converged").sum())
        conv_lim = int((both["status_lim"] == "converged").sum())
        ok_free = both[both["status_free"] == "converged"]
        out[label] = {
            "scenes": n,
            "converged_unlimited": conv_free / n,
            "converged_unlimited_ci": wilson(conv_free, n),
            "converged_limited": conv_lim / n,
            "converged_limited_ci": wilson(conv_lim, n),
            "unlimited_successes_over_a_limit": float((ok_free["peak_tau_ratio_free"] > 1.0).mean()) if len(ok_free) else None,
            "both_converged": int(((both["status_free"] == "converged") & (both["status_lim"] == "converged")).sum()),
            "median_t_converged_unlimited": float(both.loc[both["status_free"] == "converged", "t_converged_free"].median()),
            "median_t_converged_limited": float(both.loc[both["status_lim"] == "converged", "t_converged_lim"].median()),
            "limited_status": g["status"].value_counts(normalize=True).round(3).to_dict(),
        }
    return out


def goal_clearances(folder: Path, scenes: pd.DataFrame) -> pd.Series:
    """The robot's clearance at its goal configuration to the nearest obstacle, per scene (drawn again by seed)."""
    from mobman_pin.geometry.proximity import RobotProximity
    from mobman_pin.scenario import build_robot
    from mobman_pin.sweep import SceneSpec, random_scene
    from mobman_pin.sweep.scenes import template

    spec = json.loads((folder / "sweep.json").read_text())["definition"]["spec"]
    spec["distance"], spec["kinds"] = tuple(spec["distance"]), tuple(spec["kinds"])
    robot = build_robot(template(spec["robot"]))
    out = {}
    for scene, seed, density in scenes[["scene", "seed", "density"]].drop_duplicates().itertuples(index=False):
        sc = random_scene(int(seed), SceneSpec(**spec, density=float(density)), robot=robot).scenario
        if not sc.obstacles:
            out[scene] = np.inf
            continue
        near = RobotProximity(robot, sc.obstacles)
        out[scene] = float(near.clearances(near.pairs(sc.q_goal)).min())
    return pd.Series(out, name="goal_clearance")


def by_goal_clearance(rows: pd.DataFrame, rho0: float = 1.0) -> dict:
    """Outcome rates per variant for goals within rho0 of an obstacle and beyond it."""
    out = {}
    for label, g in rows.groupby("label", sort=False):
        near = g["goal_clearance"] < rho0
        line = {}
        for name, part in (("goal within rho0 of an obstacle", g[near]), ("goal beyond rho0", g[~near])):
            n = len(part)
            k = int((part["status"] == "converged").sum())
            m = int((part["status"] == "local minimum").sum())
            line[name] = {"n": n, "converged": k / n if n else None, "converged_ci": wilson(k, n), "local_minimum": m / n if n else None}
        out[label] = line
    return out


def _labelled(rows: pd.DataFrame) -> pd.DataFrame:
    table = summary(rows)
    return rows.merge(table[["variant", "label"]], on="variant")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("main", type=Path, help="the folder of the main sweep")
    ap.add_argument("limited", type=Path, nargs="?", help="the folder of the limited sweep (optional)")
    ap.add_argument("--json", help="write the figures to this file")
    ap.add_argument("--png", help="copy the main sweep's success-against-density plot here")
    ns = ap.parse_args(argv)
    rows = _labelled(pd.read_parquet(ns.main / "rows.parquet"))
    print(markdown(summary(rows)))
    by_density = summary(rows, by=("variant", "density"))
    print()
    print(markdown(by_density, columns=("label", "density", "n", "converged", "local minimum", "collision")))
    result = {
        "scenes": int(rows["scene"].nunique()),
        "runs": int(len(rows)),
        "summary": summary(rows).to_dict(orient="records"),
        "by_density": by_density.to_dict(orient="records"),
        "local_minima": minima(rows),
        "wall_time_s": float(rows["wall_time"].sum()),
    }
    print(json.dumps(result["local_minima"], indent=1))
    rows = rows.merge(goal_clearances(ns.main, rows), left_on="scene", right_index=True)
    result["by_goal_clearance"] = by_goal_clearance(rows)
    print(json.dumps(result["by_goal_clearance"], indent=1))
    if ns.limited is not None:
        lim = _labelled(pd.read_parquet(ns.limited / "rows.parquet"))
        print(markdown(summary(lim)))
        result["limited_summary"] = summary(lim).to_dict(orient="records")
        result["limits_cost"] = limits_cost(rows, lim)
        result["limited_local_minima"] = minima(lim)
        print(json.dumps(result["limits_cost"], indent=1))
    if ns.png:
        shutil.copy(ns.main / "success_vs_density.png", ns.png)
    if ns.json:
        Path(ns.json).write_text(strict_json.dumps(result, indent=1, default=float))
        print(f"wrote {ns.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
