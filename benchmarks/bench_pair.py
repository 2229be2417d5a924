"""Two checkouts of the package, timed turn by turn: is B slower than A, and by how much?

Separate runs of one script drift by 3-5 % with the machine's state, more than most changes cost. Here two
long-lived worker processes, one per checkout, each with its engine compiled and warmed up, run the same case in
turns (A then B, then B then A, ...), so both see the same machine at nearly the same moment; the result is the
median of the per-turn ratios B/A of the loop's time per step, with its interquartile range. Cases: the paper
run (compiled engine, the default scenario) and TIAGo's shipped scenario.

Code layout alone moves the loop by about 2 % (``docs/design.md``, "One step, one stop rule"): a ratio within
that is not a cost of the change.

    git worktree add /tmp/base <rev>
    python benchmarks/bench_pair.py /tmp/base . [--turns 21] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine, write_json  # noqa: E402

CASES = ("paper", "tiago")


def worker() -> None:
    """Build the cases, run each once (compile, warm up), then time one run per case named on stdin."""
    warnings.simplefilter("ignore")  # TIAGo's inertia warning
    from mobman_pin.pipeline import run_scenario
    from mobman_pin.scenario import build_robot, load_scenario, paper_scenario, shipped_scenario

    tiago = load_scenario(shipped_scenario("tiago"))
    cases = {"paper": (paper_scenario(), None), "tiago": (tiago, build_robot(tiago))}
    for sc, robot in cases.values():
        run_scenario(sc, robot=robot, engine="compiled")
    print("ready", flush=True)
    for line in sys.stdin:
        sc, robot = cases[line.strip()]
        r = run_scenario(sc, robot=robot, engine="compiled").result
        print(json.dumps(r.wall_time / len(r.t) * 1e6), flush=True)


def _start(tree: Path) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONPATH=str(tree))
    p = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--worker"], cwd=tree, env=env, text=True,
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)  # fmt: skip
    return p


def _ask(p: subprocess.Popen[str], case: str) -> float:
    assert p.stdin is not None and p.stdout is not None
    p.stdin.write(case + "\n")
    p.stdin.flush()
    return float(json.loads(p.stdout.readline()))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", type=Path, nargs="?", help="checkout A (the base)")
    ap.add_argument("b", type=Path, nargs="?", help="checkout B (the change)")
    ap.add_argument("--turns", type=int, default=21, help="turns per case (default 21)")
    ap.add_argument("--json", type=Path, help="write the results here")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ns = ap.parse_args(argv)
    if ns.worker:
        worker()
        return 0
    for name, tree in (("a", ns.a), ("b", ns.b)):
        if tree is None or not (tree / "mobman_pin" / "__init__.py").is_file():
            ap.error(f"{name}={tree}: expected a checkout of mobman_pin (a folder holding mobman_pin/__init__.py)")
    if not 3 <= ns.turns <= 1000:
        ap.error(f"--turns {ns.turns}: expected 3 to 1000")
    procs = [_start(ns.a.resolve()), _start(ns.b.resolve())]
    try:
        for p in procs:
            assert p.stdout is not None
            if p.stdout.readline().strip() != "ready":
                raise SystemExit(f"error: the worker in {p.args} did not start (run it alone to see why)")
        out = {"machine": machine(), "a": str(ns.a), "b": str(ns.b), "turns": ns.turns, "cases": {}}
        for case in CASES:
            a, b = np.zeros(ns.turns), np.zeros(ns.turns)
            for i in range(ns.turns):
                first = i % 2
                for k in (first, 1 - first):
                    (a, b)[k][i] = _ask(procs[k], case)
            r = b / a
            row = {"a_us": float(np.median(a)), "b_us": float(np.median(b)), "ratio": float(np.median(r)),
                   "ratio_q1": float(np.percentile(r, 25)), "ratio_q3": float(np.percentile(r, 75))}  # fmt: skip
            out["cases"][case] = row
            print(f"{case:6s} A {row['a_us']:.3f} us/step, B {row['b_us']:.3f}: B/A {row['ratio']:.4f} "
                  f"(IQR {row['ratio_q1']:.4f}-{row['ratio_q3']:.4f}, {ns.turns} turns)")  # fmt: skip
    finally:
        for p in procs:
            if p.stdin is not None:
                p.stdin.close()
            p.wait(timeout=60)
    if ns.json:
        write_json(ns.json, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
