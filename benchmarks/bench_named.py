"""The named robots' shipped runs on both engines, and their mesh links' hulls against the meshes.

For each installed named robot (TIAGo, Stretch, Albert), in one process:

* the shipped scenario (``mobman_pin/scenarios/NAME.toml``: obstacles, limits, the inertial repulsion, the
  guided planner) on the compiled engine (median of ``--repeats`` runs, compiled before timing) and once on the
  Pinocchio engine: the real-time factor (simulated over wall time) of the loop alone (what the CLI reports)
  and of the whole ``run_scenario`` (its route, controller and packing too), the loop's wall time per step,
  the run's CPU time per step, status;
* MuJoCo stepping the same URDF bare (RK4, no controller, no contacts): the locked joints fixed, a planar root
  (x, y, phi) on the same root link, the wheels as hinges, static bodies fused; built from the model's own URDF
  text (``MobileManipulator.urdf_xml``) in the same process; the compiled loop's wall time per step over MuJoCo's step;
* each mesh link's convex hull, and the convex pieces the default proximity keeps, against its mesh: how far
  their surface stands off the mesh (``mobman_pin.geometry.pieces.standoff``) [mm].

    python benchmarks/bench_named.py [--quick] [--repeats N] [--json FILE]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import machine, table, write_json  # noqa: E402

from mobman_pin.dynamics import robots  # noqa: E402
from mobman_pin.dynamics.model import P_LINK  # noqa: E402
from mobman_pin.geometry import hulls, pieces  # noqa: E402
from mobman_pin.pipeline import run_scenario  # noqa: E402
from mobman_pin.scenario import build_robot, load_scenario, shipped_scenario  # noqa: E402


def _timed(sc, robot, engine: str) -> dict:
    wall, cpu = time.perf_counter(), time.process_time()
    run = run_scenario(sc, robot=robot, engine=engine)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    n, loop = len(run.result.t), run.result.wall_time
    return {"engine": run.engine_name, "status": run.result.status, "simulated_s": float(run.result.t[-1]), "wall_s": wall,
            "real_time_factor": float(run.result.t[-1]) / wall, "cpu_us_per_step": cpu / max(n, 1) * 1e6, "loop_wall_s": loop,
            "loop_real_time_factor": float(run.result.t[-1]) / loop, "loop_us_per_step": loop / max(n, 1) * 1e6}  # fmt: skip


def mujoco_bare_step_us(robot, dt: float, n: int = 2000, repeats: int = 3) -> float | None:
    """MuJoCo's RK4 step [us] on ``robot``'s URDF with its locked joints fixed and a planar root; None without mujoco."""
    try:
        import mujoco
    except ImportError:
        return None
    import xml.etree.ElementTree as ET

    root = ET.fromstring(robot.urdf_xml)
    for link in root.findall("link"):  # contacts off and no mesh files: the bare rigid-body dynamics
        for tag in ("visual", "collision"):
            for e in link.findall(tag):
                link.remove(e)
        inertia = link.find("inertial/inertia")
        if inertia is not None:  # MuJoCo refuses a moment that is not positive (TIAGo's antennas: -3.5e-8 kg m^2)
            keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
            v = {k: float(inertia.get(k, 0.0)) for k in keys}
            I = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]])
            if np.linalg.eigvalsh(I).min() <= 0.0:
                for k in keys:
                    inertia.set(k, repr(max(abs(v[k]), 1e-8)) if k in ("ixx", "iyy", "izz") else "0")
    for j in root.findall("joint"):
        if j.get("name") in robot.locked_joints:
            j.set("type", "fixed")
        for e in j.findall("dynamics"):  # the package's model has no joint damping (Stretch's wheels: unstable explicitly)
            j.remove(e)
    root.insert(0, ET.Element("mujoco"))
    ET.SubElement(root[0], "compiler", fusestatic="true", discardvisual="true", inertiafromgeom="false", balanceinertia="true",
                  boundmass="1e-3", boundinertia="1e-5")  # massless moving links (Stretch, Albert) would make M singular
    spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
    base = spec.body(P_LINK)
    for name, kind, axis in (("x", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0]), ("y", mujoco.mjtJoint.mjJNT_SLIDE, [0, 1, 0]),
                             ("phi", mujoco.mjtJoint.mjJNT_HINGE, [0, 0, 1])):  # fmt: skip
        joint = base.add_joint()
        joint.name, joint.type, joint.axis = name, kind, axis
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.timestep = dt
    model = spec.compile()
    data = mujoco.MjData(model)
    walls = []
    for _ in range(repeats):
        mujoco.mj_resetData(model, data)
        for _ in range(100):
            mujoco.mj_step(model, data)
        t0 = time.perf_counter()
        for _ in range(n):
            mujoco.mj_step(model, data)
        walls.append((time.perf_counter() - t0) / n * 1e6)
    return float(np.median(walls))


def _standoff(robot) -> list[dict]:
    """Per mesh link: how far its one hull, and the pieces the default proximity keeps, stand off the mesh [mm].

    ``pieces.standoff``: sampled on their faces, points inside the mesh left out.
    """
    out = []
    for g in robot.collision_model.geometryObjects:
        mesh = pieces.mesh_triangles(g.geometry)
        if mesh is None:
            continue
        p = pieces.decompose(*mesh)
        out.append({"link": g.name, "vertices": len(mesh[0]), "hull_vertices": len(hulls.convex_hull(mesh[0]).vertices),
                    "hull_mm": 1e3 * p.hull_standoff, "pieces": len(p.hulls), "pieces_mm": 1e3 * p.standoff})  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="one robot's runs cut to 5 s, fewer hull samples")
    ap.add_argument("--repeats", type=int, default=3, help="compiled runs per robot (default 3)")
    ap.add_argument("--json", help="write the results to this file")
    ns = ap.parse_args(argv)
    rows, excess = [], {}
    names = [n for n, ok in robots.available().items() if ok and n != "paper"]
    for name in names[:1] if ns.quick else names:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sc = load_scenario(shipped_scenario(name))
            robot = build_robot(sc)
        if ns.quick:
            sc = sc.replace(duration=5.0)
        _timed(sc.replace(duration=0.01), robot, "compiled")  # compile (or load numba's cache) before timing
        compiled = [_timed(sc, robot, "compiled") for _ in range(1 if ns.quick else ns.repeats)]
        ref = _timed(sc, robot, "pinocchio")
        best = sorted(compiled, key=lambda r: r["wall_s"])[len(compiled) // 2]
        mj = mujoco_bare_step_us(robot, sc.dt)
        rows.append({"robot": name, "nv": robot.nv, "links": len(robot.collision_model.geometryObjects), "compiled": best,
                     "pinocchio": ref, "speedup": ref["wall_s"] / best["wall_s"], "mujoco_bare_step_us": mj,
                     "compiled_over_mujoco": None if mj is None else best["loop_us_per_step"] / mj})  # fmt: skip
        excess[name] = _standoff(robot)
    print(table([(r["robot"], r["nv"], r["links"], r["compiled"]["status"], r["pinocchio"]["status"], f"{r['compiled']['simulated_s']:.2f}",
                  f"{r['pinocchio']['simulated_s']:.2f}", f"{r['compiled']['loop_real_time_factor']:.1f}",
                  f"{r['compiled']['real_time_factor']:.1f}", f"{r['pinocchio']['real_time_factor']:.2f}", f"{r['compiled']['loop_us_per_step']:.1f}",
                  f"{r['compiled']['cpu_us_per_step']:.1f}", f"{r['speedup']:.0f}",
                  "-" if r["mujoco_bare_step_us"] is None else f"{r['mujoco_bare_step_us']:.1f}",
                  "-" if r["compiled_over_mujoco"] is None else f"{r['compiled_over_mujoco']:.2f}") for r in rows],
                ("robot", "nv", "links", "compiled", "pinocchio", "t compiled [s]", "t pinocchio [s]", "RTF compiled loop",
                 "RTF compiled run", "RTF pinocchio run", "loop/step compiled [us]", "CPU/step compiled run [us]", "speedup", "MuJoCo bare step [us]", "compiled / MuJoCo")))  # fmt: skip
    for name, links in excess.items():
        worst = max(links, key=lambda e: e["hull_mm"])
        cut = [e for e in links if e["pieces"] > 1]
        print(f"{name}: {len(links)} mesh links; the hulls stand off their meshes by at most {worst['hull_mm']:.1f} mm "
              f"({worst['link']}); cut into pieces: " + (", ".join(f"{e['link']} {e['hull_mm']:.1f} -> {e['pieces_mm']:.1f} mm "
              f"({e['pieces']} pieces)" for e in cut) or "none"))  # fmt: skip
    write_json(ns.json, {"machine": machine(), "runs": rows, "standoff": excess})
    return 0


if __name__ == "__main__":
    sys.exit(main())
