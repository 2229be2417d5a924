"""Scaling: projected dynamics against the number of DoF, and distance queries against the obstacles.

1. Robots from example-robot-data (and the paper robot): the cost of one
   forward-dynamics step, CRBA + RNEA + solve, with the projection through
   S(q) where the robot has a wheeled base (TIAGo: planar root, wheels locked,
   v = [w_r, w_l, joints]) and plain CRBA/RNEA otherwise.
2. The paper robot among 1 to 1000 random primitives, and near scans of 1e3
   to 1e6 points: the cost of the distance queries and whole-body forces of
   one control step.

Plots both to PNG.

    python benchmarks/bench_scaling.py [--quick] [--json FILE] [--out DIR]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine, per_call, table, write_json  # noqa: E402

from mobman_pin import MobileManipulator  # noqa: E402
from mobman_pin.geometry.obstacles import Box, Cylinder, ScannedObstacle, Sphere  # noqa: E402
from mobman_pin.pipeline import build_controller  # noqa: E402
from mobman_pin.scenario import paper_scenario  # noqa: E402

#: the paper's unlimited law with the plain field: what the compiled engine runs (the default law is limited)
PAPER_LAW = {"limits": False, "escape": "none"}


def dof_scaling(n: int, repeats: int) -> list[dict]:
    rows = []
    robot = MobileManipulator.from_params()
    q0 = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    v0, t0 = np.full(5, 0.3), np.full(5, 0.1)
    t = per_call(lambda: robot.forward_dynamics(q0, v0, t0), n, repeats)
    rows.append({"robot": "paper robot (projected)", "nv_full": robot.model.nv, "nv_reduced": robot.nv, **t})
    try:
        import example_robot_data as erd
    except ImportError:
        print("example-robot-data is not installed: only the paper robot")
        return rows
    for name in ("ur5", "panda", "solo12", "anymal", "talos", "romeo"):
        model = erd.load(name).model
        data = model.createData()
        q, v, tau = pin.neutral(model), np.full(model.nv, 0.1), np.full(model.nv, 0.1)

        eps = 1e-9 * np.eye(model.nv)  # some models have massless links: a tiny armature keeps M invertible

        def step(model=model, data=data, q=q, v=v, tau=tau, eps=eps):
            M = pin.crba(model, data, q)
            M = np.triu(M) + np.triu(M, 1).T + eps
            return np.linalg.solve(M, tau - pin.nonLinearEffects(model, data, q, v))

        rows.append({"robot": name, "nv_full": model.nv, "nv_reduced": model.nv, **per_call(step, n, repeats)})
    # the named mobile manipulators: the package API (wheels as bodies, projected through S)
    import warnings

    from mobman_pin.dynamics import robots

    for name in ("tiago", "stretch", "albert"):
        if not robots.available()[name]:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = robots.load(name)
        qh, vh, th = robots.home(r), np.full(r.nv, 0.1), np.full(r.nv, 0.1)
        rows.append({"robot": f"{name} (projected)", "nv_full": r.model.nv, "nv_reduced": r.nv,
                     **per_call(lambda r=r, qh=qh, vh=vh, th=th: r.forward_dynamics(qh, vh, th), n, repeats)})  # fmt: skip
    return rows


def obstacle_scaling(quick: bool, n: int, repeats: int) -> tuple[list[dict], list[dict]]:
    robot = MobileManipulator.from_params()
    sc = paper_scenario().replace(**PAPER_LAW)
    q = np.array([2.0, 1.5, 0.7, 0.3, 0.8, -0.6])
    rng = np.random.default_rng(0)
    prims = []
    counts = [1, 10, 100] if quick else [1, 3, 10, 30, 100, 300, 1000]  # quick: the script's smoke test (tests/test_benchmarks.py)
    for k in counts:
        obstacles = []
        for i in range(k):
            c = np.array([*rng.uniform(-8, 12, 2), 0.3])
            kind = i % 3
            obstacles.append(
                Sphere(center=c, radius=0.3) if kind == 0 else Box(center=c, size=(0.4, 0.6, 0.6)) if kind == 1 else Cylinder(center=c, radius=0.25, height=0.6)
            )
        obstacles[0] = Sphere(center=np.array([3.3, 2.4, 0.5]), radius=0.2)  # one always near the robot
        ctrl = build_controller(robot, sc.replace(obstacles=tuple(obstacles)))
        qm = robot.model_configuration(q)
        X = robot.output(q)

        def repel(ctrl=ctrl):
            pin.computeJointJacobians(robot.model, robot.data, qm)
            return ctrl.repulsion(q, X)

        prims.append({"obstacles": k, **per_call(repel, max(10, n // k), repeats)})
    scans = []
    sizes = [0.05, 0.016] if quick else [0.05, 0.016, 0.005, 0.0016]
    for res in sizes:
        ball = Sphere(center=np.array([3.6, 2.6, 0.6]), radius=0.8, name="ball")
        t0 = time.perf_counter()
        scan = ScannedObstacle(ball, sensor=[0.0, 0.0, 0.8], resolution=res)
        build = time.perf_counter() - t0
        ctrl = build_controller(robot, sc.replace(obstacles=(scan,)))
        X, qm = robot.output(q), robot.model_configuration(q)

        def repel(ctrl=ctrl):
            pin.computeJointJacobians(robot.model, robot.data, qm)
            return ctrl.repulsion(q, X)

        scans.append({"points": len(scan.points), "triangles": len(scan.triangles), "build_s": build,
                      **per_call(repel, 20 if len(scan.points) < 1e5 else 3, 3)})  # fmt: skip
    return prims, scans


def plot(dof: list[dict], prims: list[dict], scans: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    for r in dof:
        ax.scatter(r["nv_full"], r["median_us"], color="tab:red" if "projected" in r["robot"] else "tab:blue")
        ax.annotate(r["robot"], (r["nv_full"], r["median_us"]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("degrees of freedom of the model (nv)")
    ax.set_ylabel("one forward-dynamics step [us] (median)")
    ax.set_title("CRBA + RNEA + solve; red: projected through S(q)")
    ax.grid(alpha=0.3)
    fig.savefig(out / "scaling_dof.png", dpi=120)
    plt.close(fig)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    axes[0].loglog([p["obstacles"] for p in prims], [p["median_us"] for p in prims], "o-")
    axes[0].set_xlabel("number of primitive obstacles")
    axes[0].set_ylabel("distances + whole-body forces per step [us]")
    axes[1].loglog([s["points"] for s in scans], [s["median_us"] for s in scans], "o-", color="tab:red")
    axes[1].set_xlabel("points in the scan")
    axes[1].set_ylabel("distances + whole-body forces per step [us]")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("Obstacle queries of one control step (coal, broad phase, rho0 = 1 m)")
    fig.savefig(out / "scaling_obstacles.png", dpi=120)
    plt.close(fig)
    print(f"wrote {out / 'scaling_dof.png'} and {out / 'scaling_obstacles.png'}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    ns = ap.parse_args(argv)
    n, repeats = (200, 5) if ns.quick else (2000, 7)
    dof = dof_scaling(n, repeats)
    print(table([(r["robot"], r["nv_full"], r["nv_reduced"], f"{r['median_us']:.2f}", f"{r['iqr_us']:.2f}") for r in dof],
                ("robot", "nv", "reduced nv", "median [us]", "IQR [us]")))  # fmt: skip
    prims, scans = obstacle_scaling(ns.quick, n // 4, repeats)
    print()
    print(table([(p["obstacles"], f"{p['median_us']:.1f}") for p in prims], ("primitives", "per step [us]")))
    print()
    print(table([(s["points"], s["triangles"], f"{s['build_s']:.2f}", f"{s['median_us']:.1f}") for s in scans],
                ("scan points", "triangles", "build [s]", "per step [us]")))  # fmt: skip
    plot(dof, prims, scans, ns.out)
    write_json(ns.json, {"machine": machine(), "quick": ns.quick, "dof": dof, "primitives": prims, "scans": scans})
    return 0


if __name__ == "__main__":
    sys.exit(main())
