"""The main job: ``python -m mobman_pin.run`` simulates the paper's scenario (section 5), or any robot's.

``--robot tiago`` (stretch, albert) runs the scenario shipped for that robot
(``mobman_pin/scenarios/NAME.toml``); ``--robot FILE.urdf`` (with
``--wheel-joints`` and ``--ee-frame``) drives any differential-drive URDF 2 m
ahead with its arm in its home posture; ``--scenario FILE`` runs a file
(``docs/scenario.md``), on its own ``robot`` unless ``--robot`` is given.

Writes into ``--out`` (default ``out/``): ``fig2_wheel_torques.png``,
``fig3_link_torques.png``, ``top_view.png``, ``task_error_clearance.png``,
``summary.json`` and ``trajectory.npz``; prints a summary table. Exits 0 only
when the run converged without collision.
"""

from __future__ import annotations

import argparse
import errno
import math
import sys
import traceback
from collections.abc import Callable
from pathlib import Path

import numpy as np

from . import outputs, plots, robot_options, strict_json, viewer
from .console import SignalStop, StopSignals, check_argument_count, one_line_warnings
from .control.modes import ESCAPES, LAWS, REPULSIONS
from .control.potentials import Attractive, GoalScaling
from .dynamics.robots import ROBOTS
from .engine import capability
from .exceptions import MobmanError, OutputError, RunInterrupted, ScenarioError
from .geometry.proximity import MESH_MODES
from .pipeline import ENGINES, Run, choose_engine, run_scenario
from .planner import planner_names
from .planner.placement import EEGoal
from .scenario import (
    build_robot,
    is_description,
    paper_scenario,
    read_scenario_file,
    scenario_from_dict,
    shipped_scenario,
)


def _kv(text: str) -> str | float:
    if text == "critical":
        return text
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--kv takes a number >= 0 or 'critical', got {text!r}") from None
    if not np.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"--kv takes a number >= 0 or 'critical', got {text!r}")
    return value


EXIT_CODES = """exit status:
  0  the run converged without collision
  1  the run ended without converging (local minimum, collision, divergence, or time out); an error: line says why
  2  bad input (option, scenario file, output folder) or a missing dependency; nothing was simulated
  3  an internal error (a bug: please report it); an error: line names it, --debug prints the traceback
  130, 143  stopped by SIGINT (Ctrl-C) or SIGTERM: the run so far is written into --out (status interrupted)"""


#: the compile time of the first run, measured by benchmarks/bench_compile.py (results/bench_compile.json: 117.3 s
#: cold against 4.7 s warm, on the 2-core machine, 2026-12-18; 88 s before the tree kernels and the hulls)
COMPILE_NOTICE = "about 2 min on 2 cores"

#: the files a run writes into --out (:func:`write_outputs`), in the order written
FIGURES = ("fig2_wheel_torques.png", "fig3_link_torques.png", "top_view.png", "task_error_clearance.png")
OUTPUTS = ("summary.json", "trajectory.npz", *FIGURES)


def _writable_dir(path: Path, option: str) -> None:
    """Create ``path`` and check that a file can be written in it, before any simulation."""
    import tempfile

    try:
        if path.exists() and not path.is_dir():
            raise ScenarioError(f"{option} {path}: is a file, not a folder; name a folder to write into")
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise ScenarioError(f"{option} {path}: cannot write there ({exc.strerror or exc})") from None


def _is_dir(path: Path, option: str) -> bool:
    """Whether ``path`` is a folder; a name the file system refuses (too long) is refused, naming the option."""
    try:
        return path.is_dir()
    except OSError as exc:
        raise ScenarioError(f"{option} {path}: {exc.strerror or exc}") from None


def parser() -> argparse.ArgumentParser:
    """The command line of ``python -m mobman_pin.run``."""
    p = argparse.ArgumentParser(
        prog="python -m mobman_pin.run", description=__doc__.split("\n")[0], epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    p.add_argument("--robot", help="a named robot (paper, tiago, stretch, albert) or a URDF file (default: the scenario's, else paper)")
    robot_options.add_robot_options(p)
    p.add_argument("--scenario", type=Path, help="a TOML or JSON scenario file (default: the paper's, or the robot's shipped one)")
    p.add_argument("--duration", type=robot_options.positive, help="simulated time [s] (default: the scenario's; 30 for the paper's)")
    p.add_argument("--dt", type=robot_options.positive, help="integration step [s] (default 0.001)")
    p.add_argument("--kv", type=_kv, help="damping gain [1/s], or 'critical' for 2 sqrt(kp) (default kv = kp)")
    p.add_argument("--law", choices=LAWS, default="corrected", help="torque law (default corrected)")
    p.add_argument("--repulsion", choices=REPULSIONS, default=None,
                   help="where repulsion acts: whole-body (forces on every link), inertial (accelerations of every link), paper (A and the base) (default: the scenario's; whole-body for the paper's)")  # fmt: skip
    p.add_argument("--no-obstacles", action="store_true", help="remove every obstacle (default: keep them)")
    p.add_argument("--goal-scaling", action="store_true",
                   help="fade the repulsion near the goal, min(1, |X - X_d| / 1 m)^2 (Ge & Cui 2000) (default: the scenario's, plain FIRAS)")
    p.add_argument("--no-limits", action="store_true", help="the paper's unlimited law: no effort, range or speed limits (default: obey the URDF's)")
    p.add_argument("--escape", choices=ESCAPES, default=None, help="local-minimum escape of planner 'field' (default: the scenario's, detour)")
    p.add_argument("--planner", choices=planner_names(), default=None,
                   help="guided: a route for the base, a carrot along it, then parking at the goal configuration; field: the "
                        "paper's field with --escape (default: the scenario's, guided)")  # fmt: skip
    p.add_argument("--ee-goal", type=float, nargs=3, metavar=("X", "Y", "Z"), default=None,
                   help="bring the end effector to this point [m, world frame; the floor is at z = -R]: the planner chooses "
                        "where the base stands and the arm's posture (replaces the scenario's goal; default: its goal)")  # fmt: skip
    p.add_argument("--meshes", choices=MESH_MODES, default=None,
                   help="a mesh link as: pieces (its convex hull, or convex pieces where the hull stands off the mesh by more "
                        "than 2 cm), hull (its convex hull), exact (the mesh: the Pinocchio engine only) (default: the scenario's, pieces)")  # fmt: skip
    p.add_argument(
        "--engine", choices=ENGINES, default="auto",
        help="pinocchio (reference), compiled (the whole run in one numba loop) or auto (compiled where it can be; default)",
    )  # fmt: skip
    p.add_argument("--out", type=_folder, default=Path("out"), help="output directory (default out/)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (none either when the output is not a terminal)")
    p.add_argument("--debug", action="store_true", help="print the traceback of an internal error (exit status 3)")
    p.add_argument("--meshcat", action="store_true", help="replay the run in the meshcat viewer (needs meshcat; default off)")
    p.add_argument("--html", type=Path, help="write a self-contained HTML animation to this file (needs meshcat; default none)")
    return p


def summary_table(run: Run) -> str:
    """The run's summary as the two-column table printed at the end of a run."""
    s = run.result.summary()
    route = None if run.plan is None else run.plan.route
    rows = [
        ("status", s["status"]),
        ("converged", str(s["converged"])),
        ("tasks converged / configuration reached", f"{s['tasks_converged']} / {s['configuration_reached']}"),
        ("final task error |X - X_d|", f"{s['final_task_error']:.3e} m"),
    ]
    cfg = s["final_configuration_error"]
    if cfg is not None:
        rows += [("final heading error", f"{cfg['heading_deg']:.1f} deg"),
                 ("final largest joint error", f"{cfg['max_abs_joint']:.3f} rad or m")]  # fmt: skip
    clear = s["min_clearance"]
    names = list(clear)
    shown = plots.nearest_obstacles(np.array([[math.nan if clear[k] is None else clear[k] for k in names]]))  # one row: the least
    rows += [(f"min clearance: {names[i]}", f"{clear[names[i]]:.4f} m") for i in shown]
    if len(shown) < len(names):
        rows.append((f"min clearance: the other {len(names) - len(shown)}", f"above {clear[names[shown[-1]]]:.4f} m (all in summary.json)"))
    ratios = s["limits"]["max_torque_ratio"]
    units = dict(zip(s["tau_names"], ["N m", "N m"] + ["N" if t == "prismatic" else "N m" for t in run.robot.joint_types], strict=True))
    rows += [(f"max |{k}|", f"{v:.2f} {units[k]}" + (f"  ({100 * ratios[k]:.0f} % of its limit)" if k in ratios else ""))
             for k, v in s["max_abs_torque"].items()]  # fmt: skip
    for kind in ("position_violations", "velocity_violations"):
        rows += [(f"{kind.split('_')[0]} limit exceeded: {k}", f"{v:.3g}") for k, v in s["limits"][kind].items()]
    rows += [
        ("max lateral slip (integrated path)", f"{s['max_lateral_slip']:.2e} m/s"),
        ("lateral drift", f"{s['lateral_drift']:.2e} m"),
        ("energy balance E - E0 - work", f"{s['energy_balance']:.2e} J"),
        ("min sigma(J)", f"{s['min_singular_value']:.3e}"),
        ("simulated time", f"{s['sim_time_s']:.3f} s"),
        ("wall time", f"{s['wall_time_s']:.2f} s"),
        ("real-time factor", f"{s['real_time_factor']:.2f}x" if s["real_time_factor"] else "-"),
        ("planner", str(run.scenario.planner) + ("" if route is None else f" (route {route.length:.2f} m, tier {route.tier})")),
        ("engine", run.engine_name),
    ]
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"  {k:<{width}}  {v}" for k, v in rows)


def top_view_rows(run: Run) -> dict:
    """The rows of X that the top view draws (:attr:`Run.path_rows`) and its title."""
    ee, base = run.path_rows
    return {"ee_row": ee, "base_row": base, "title": f"Top view: {run.scenario.name}"}


def write_outputs(run: Run, out: Path) -> dict:
    """summary.json, trajectory.npz and the plots of a run into ``out``, in that order (the record first).

    Each file is written whole or not at all (:func:`mobman_pin.outputs.write_file`).

    Raises:
        OutputError: a file could not be written; the message names it, the reason, and the files kept.
    """
    out.mkdir(parents=True, exist_ok=True)
    r = run.result
    route = None if run.plan is None else run.plan.route
    summary = r.summary()
    summary.update(
        scenario=run.scenario.name,
        robot=run.robot.name,
        joint_names=list(run.robot.joint_names),
        locked_joints={n: {"value": v, "reason": run.robot.lock_reasons[n]} for n, v in run.robot.locked_joints.items()},
        tasks=run.controller.tasks.names(),
        limits_enforced=run.controller.limits is not None,
        escape=run.controller.escape,
        planner=run.scenario.planner,
        meshes=run.scenario.meshes,
        route=None if route is None else {
            "length_m": route.length, "tier": route.tier, "radius_m": route.radius,
            "waypoints": route.points.tolist(), "replans": run.controller.guide.replans,  # type: ignore[union-attr]
        },  # fmt: skip
        law=run.controller.law,
        repulsion=run.controller.repulsion_mode,
        engine=run.engine_name,
        gains={"kp": run.scenario.kp, "kv": run.scenario.kv, "k0": run.scenario.k0, "rho0": run.scenario.rho0},
        X_s=run.X_s.tolist(),
        X_d=run.X_d.tolist(),
        dt=run.scenario.dt,
        params=run.scenario.params.as_dict(),
    )
    if run.placement is not None:
        q = run.placement.q
        summary["placement"] = {"x": float(q[0]), "y": float(q[1]), "phi_deg": math.degrees(q[2]),
                                "joints": dict(zip(run.robot.joint_names, q[3:].tolist(), strict=True)),
                                "route_length_m": run.placement.route_length, "clearance_m": run.placement.clearance}  # fmt: skip
    if run.final_ee_error is not None:
        summary["final_ee_error"] = {"position_m": run.final_ee_error[0], "angle_deg": math.degrees(run.final_ee_error[1])}
    text = strict_json.dumps(summary, indent=2)
    wheels, links, top, error = FIGURES
    writers: dict[str, Callable[[Path], object]] = {
        "summary.json": lambda tmp: tmp.write_text(text),
        "trajectory.npz": r.save_npz,
        wheels: lambda tmp: plots.wheel_torques(r, tmp),
        links: lambda tmp: plots.link_torques(r, tmp),
        top: lambda tmp: plots.top_view(r, run.scenario.obstacles, tmp, **top_view_rows(run)),
        error: lambda tmp: plots.task_error_and_clearance(r, tmp),
    }
    written: list[str] = []
    for name, write in writers.items():
        try:
            outputs.write_file(out / name, write)
        except OutputError as exc:
            kept = f"; written: {', '.join(written)}" if written else "; nothing was written"
            raise OutputError(exc.path, exc.reason + kept) from None
        written.append(name)
    return summary


def _folder(text: str) -> Path:
    """An output folder's name as typed: not blank (Path('') would be the current folder, silently)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"expected a folder to write the outputs to, got {text!r}")
    return Path(text)


def _scenario(ns: argparse.Namespace):
    """The scenario the options ask for (see the module doc)."""
    robot_table: dict | None = None
    if ns.robot is not None:

        if not is_description(ns.robot) and ns.robot not in ROBOTS:
            raise ScenarioError(f"--robot {ns.robot}: neither a named robot {list(ROBOTS)} nor a .urdf or .xacro file")
        # a file is where the user stands, not where a scenario file would be: an absolute path from here
        if is_description(ns.robot) and not Path(ns.robot).is_file():
            where = Path(ns.robot).resolve()
            raise ScenarioError(f"--robot {ns.robot}: {'is a folder' if where.is_dir() else 'no such file'} (looked for {where})")
        robot_table = robot_options.robot_table(ns.robot, ns) if is_description(ns.robot) else robot_options.merged_robot({"name": ns.robot}, ns)
    elif ns.scenario is None and robot_options.given(ns):
        raise ScenarioError("--wheel-joints, --ee-frame, --package-dir, --lock and --free describe a robot: pass it with --robot "
                            "(or --scenario, whose robot they change)")  # fmt: skip
    if ns.robot == "paper" and robot_options.given(ns):
        raise ScenarioError("--robot paper has its wheel joints and end effector fixed (right_wheel_joint, left_wheel_joint; A): "
                            "--wheel-joints, --ee-frame, --package-dir, --lock and --free are for a URDF file or another named robot")
    if ns.scenario is not None:
        data, source = read_scenario_file(ns.scenario), str(ns.scenario)
    elif robot_table is not None and "name" in robot_table and robot_table["name"] != "paper":
        path = shipped_scenario(robot_table["name"])
        data, source = read_scenario_file(path), str(path)
    elif robot_table is not None and "urdf" in robot_table:
        data, source = {"name": f"{Path(ns.robot).name.split('.')[0]}: 2 m ahead", "start": {"x": 0.0, "y": 0.0, "phi_deg": 0.0},
                        "goal": {"x": 2.0, "y": 0.0, "phi_deg": 0.0}, "duration": 20.0}, ns.robot  # fmt: skip
    else:
        return paper_scenario()
    if robot_table is not None:
        data = {**data, "robot": robot_table}
    elif ns.scenario is not None and robot_options.given(ns):
        data = {**data, "robot": robot_options.merged_robot(data.get("robot", {"name": "paper"}), ns)}
    return scenario_from_dict(data, source=source)


def _inputs(ns: argparse.Namespace, robot) -> dict[str, Path | list[Path]]:
    """The files a run reads, which no output may replace: the scenario file, the URDF and its meshes."""
    found: dict[str, Path | list[Path]] = {"the robot's URDF": robot.urdf_path}
    if ns.scenario is not None:
        found["the scenario file (--scenario)"] = ns.scenario
    meshes = [Path(g.meshPath) for m in (robot.collision_model, robot.visual_model) for g in m.geometryObjects if g.meshPath]
    found["a mesh of the robot"] = [m for m in meshes if m.is_file()]
    return found


def main(argv: list[str] | None = None) -> int:
    """The ``python -m mobman_pin.run`` command; returns its exit code (see ``EXIT_CODES``)."""
    check_argument_count("python -m mobman_pin.run", argv)
    ns = parser().parse_args(argv)
    with one_line_warnings(), StopSignals() as signals:
        try:
            return _main(ns, signals)
        except SignalStop as stop:  # before the simulation started, or during --html / --meshcat
            print(f"error: stopped by {stop}; {signals.note or 'nothing was simulated'}", file=sys.stderr)
            return 128 + stop.signum
        except Exception as exc:  # not the package's own error (those are bad input, exit 2): a bug
            if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT):  # a full disk or quota
                where = f" ({exc.filename})" if exc.filename else " (numba's compile cache, or another file of the run)"
                print(f"error: no room to write a file{where}: {exc.strerror}; free some space (or set NUMBA_CACHE_DIR to a "
                      "folder that has room) and run again", file=sys.stderr)  # fmt: skip
                return 2  # the outputs name their own file (OutputError); this is what is left: numba's cache
            if ns.debug:
                traceback.print_exc()
            hint = "" if ns.debug else " (--debug prints the traceback)"
            print(f"error: internal error: {type(exc).__name__}: {exc}{hint}", file=sys.stderr)
            return 3


def _main(ns: argparse.Namespace, signals: StopSignals) -> int:
    try:
        scenario = _scenario(ns)
        changes: dict = {}
        if ns.duration is not None:
            changes["duration"] = ns.duration
        if ns.dt is not None:
            changes["dt"] = ns.dt
        if ns.kv is not None:
            changes["kv"] = Attractive.critical_damping(scenario.kp) if ns.kv == "critical" else ns.kv
        if ns.no_obstacles:
            changes["obstacles"] = ()
        if ns.no_limits:
            changes["limits"] = False
        if ns.goal_scaling:
            changes["goal_scaling"] = GoalScaling()
        if ns.escape is not None:
            changes["escape"] = ns.escape
        if ns.planner is not None:
            changes["planner"] = ns.planner
        if ns.meshes is not None:
            changes["meshes"] = ns.meshes
        if ns.ee_goal is not None:
            if not all(math.isfinite(x) and abs(x) < 1e6 for x in ns.ee_goal):
                raise ScenarioError(f"--ee-goal {' '.join(f'{x:g}' for x in ns.ee_goal)}: expected three finite coordinates [m]")
            changes.update(ee_goal=EEGoal(np.array(ns.ee_goal)), q_goal=None, X_goal=None)
        scenario = scenario.replace(**changes)
        _writable_dir(ns.out, "--out")
        for name in OUTPUTS:  # the files the run will write: none may be a folder (checked before simulating)
            if _is_dir(ns.out / name, "--out"):
                raise ScenarioError(f"--out {ns.out}: {name} exists there as a folder; remove it or choose another --out")
        if ns.html:
            _writable_dir(ns.html.parent, "--html")
            if _is_dir(ns.html, "--html"):
                raise ScenarioError(f"--html {ns.html}: is a folder; name the HTML file to write")
        if ns.meshcat or ns.html:

            viewer.require_meshcat()

        robot = build_robot(scenario)
        if ns.meshcat or ns.html:
            viewer.check_robot_files(robot)  # only the robot's own files go into a page
        written = [("--out", ns.out / name) for name in OUTPUTS] + ([("--html", ns.html)] if ns.html else [])
        outputs.check_clashes(written, _inputs(ns, robot))
        if ns.repulsion is not None:  # the engine is chosen for the law that runs
            scenario = scenario.replace(repulsion=ns.repulsion)
        engine = choose_engine(ns.engine, robot, scenario)
        if engine == "compiled" and not capability.is_cached():
            print(f"compiling the engine (the first run after an install only: {COMPILE_NOTICE}) ...", file=sys.stderr, flush=True)
        bar = None
        if not ns.quiet:
            from tqdm import tqdm

            # total: the simulated time [s]; no bar when stderr is not a terminal (disable=None)
            bar = tqdm(total=scenario.duration, unit="s", desc="simulating", leave=False, disable=None,
                       bar_format="{desc}: {percentage:3.0f}% |{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}]")  # fmt: skip

        def progress(k: int) -> None:
            signals.defer()  # the simulation has started: a signal now ends it at a step boundary, its record kept
            if bar is not None:
                bar.update(k * scenario.dt - bar.n)

        # the scenario holds --repulsion
        run = run_scenario(scenario, law=ns.law, progress=progress, robot=robot, engine=engine, should_stop=signals.requested)
        if bar is not None:
            bar.total = bar.n = float(run.result.t[-1]) if len(run.result.t) else 0.0  # it ends where the run stopped
            bar.refresh()
            bar.close()
        signals.defer()  # a run that stopped before its first step (a signal during compiling) still writes its record
        write_outputs(run, ns.out)
        print(f"{scenario.name}: {run.result.message}")
        print(summary_table(run))
        print(f"wrote {ns.out}/")
        if signals.requested():
            when = "" if isinstance(run.error, RunInterrupted) else " after the run ended"
            t = float(run.result.t[-1]) if len(run.result.t) else 0.0
            print(f"error: stopped by {signals.name}{when} at t = {t:.3f} s; the run so far is in {ns.out}/ (status "
                  f"{run.result.status!r}){'; --html not written' if ns.html else ''}", file=sys.stderr)  # fmt: skip
            return signals.exit_code
        signals.resume(note=f"the run's outputs are in {ns.out}/")  # --html and --meshcat stop at once
        if ns.html:
            size, seconds = viewer.export_html(run, ns.html)
            print(f"wrote {ns.html} ({size / 1e6:.1f} MB in {seconds:.1f} s)")
        if ns.meshcat:
            viewer.replay_live(run)
    except MobmanError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if run.error is not None:
        print(f"error: {run.error}", file=sys.stderr)
        return 1
    if not run.result.converged:
        print(f"error: the run did not converge: {run.result.message} (status {run.result.status})", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
