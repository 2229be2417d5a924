"""The main job: ``python -m mobman_pin.run`` simulates the paper's scenario (section 5).

Writes into ``--out`` (default ``out/``): ``fig2_wheel_torques.png``,
``fig3_link_torques.png``, ``top_view.png``, ``task_error_clearance.png``,
``summary.json`` and ``trajectory.npz``; prints a summary table. Exits 0 only
when the run converged without collision.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from . import plots
from .exceptions import MobmanError, ScenarioError
from .pipeline import ENGINES, Run, run_scenario
from .planning.control import LAWS, REPULSIONS
from .planning.potentials import Attractive
from .scenario import load_scenario, paper_scenario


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


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not np.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


EXIT_CODES = """exit status:
  0  the run converged without collision
  1  the run ended without converging (local minimum, collision, divergence, or time out); an error: line says why
  2  bad input (option, scenario file, output folder) or a missing dependency; nothing was simulated"""


def _writable_dir(path: Path, option: str) -> None:
    """Create ``path`` and check that a file can be written in it, before any simulation."""
    import tempfile

    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise ScenarioError(f"{option} {path}: cannot write there ({exc.strerror or exc})") from None


def _compiled_is_cached() -> bool:
    """Whether numba has the compiled engine on disk already (the first run after an install compiles it)."""
    cache = Path(__file__).resolve().parent / "__pycache__"
    return any(cache.glob("fast.torque_law-*.nbi")) and any(cache.glob("fast.rk4_step-*.nbi"))


def parser() -> argparse.ArgumentParser:
    """The command line of ``python -m mobman_pin.run``."""
    p = argparse.ArgumentParser(
        prog="python -m mobman_pin.run", description=__doc__.split("\n")[0], epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    p.add_argument("--scenario", type=Path, help="a TOML or JSON scenario file (default: the paper's)")
    p.add_argument("--duration", type=_positive, help="simulated time [s] (default 20)")
    p.add_argument("--dt", type=_positive, help="integration step [s] (default 0.001)")
    p.add_argument("--kv", type=_kv, help="damping gain [1/s], or 'critical' for 2 sqrt(kp) (default kv = kp)")
    p.add_argument("--law", choices=LAWS, default="corrected", help="torque law (default corrected)")
    p.add_argument("--repulsion", choices=REPULSIONS, default="whole-body", help="where repulsion acts (default whole-body)")
    p.add_argument("--no-obstacles", action="store_true", help="remove every obstacle (default: keep them)")
    p.add_argument(
        "--engine", choices=ENGINES, default="auto",
        help="pinocchio (reference), compiled (numba closed forms) or auto (compiled where it can be; default)",
    )  # fmt: skip
    p.add_argument("--out", type=Path, default=Path("out"), help="output directory (default out/)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (none either when the output is not a terminal)")
    p.add_argument("--meshcat", action="store_true", help="replay the run in the meshcat viewer (needs meshcat; default off)")
    p.add_argument("--html", type=Path, help="write a self-contained HTML animation to this file (needs meshcat; default none)")
    return p


def summary_table(run: Run) -> str:
    """The run's summary as the two-column table printed at the end of a run."""
    s = run.result.summary()
    rows = [
        ("status", s["status"]),
        ("converged", str(s["converged"])),
        ("final task error |X - X_d|", f"{s['final_task_error']:.3e} m"),
    ]
    rows += [(f"min clearance: {k}", f"{v:.4f} m") for k, v in s["min_clearance"].items()]
    rows += [(f"max |{k}|", f"{v:.2f} N m") for k, v in s["max_abs_torque"].items()]
    rows += [
        ("max lateral slip (integrated path)", f"{s['max_lateral_slip']:.2e} m/s"),
        ("lateral drift", f"{s['lateral_drift']:.2e} m"),
        ("energy balance E - E0 - work", f"{s['energy_balance']:.2e} J"),
        ("min sigma(J)", f"{s['min_singular_value']:.3e}"),
        ("simulated time", f"{s['sim_time_s']:.3f} s"),
        ("wall time", f"{s['wall_time_s']:.2f} s"),
        ("real-time factor", f"{s['real_time_factor']:.2f}x" if s["real_time_factor"] else "-"),
        ("engine", run.engine),
    ]
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"  {k:<{width}}  {v}" for k, v in rows)


def write_outputs(run: Run, out: Path) -> dict:
    """Plots, summary.json and trajectory.npz of a run into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    r = run.result
    plots.wheel_torques(r, out / "fig2_wheel_torques.png")
    plots.link_torques(r, out / "fig3_link_torques.png")
    plots.top_view(r, run.scenario.obstacles, out / "top_view.png")
    plots.task_error_and_clearance(r, out / "task_error_clearance.png")
    r.save_npz(out / "trajectory.npz")
    summary = r.summary()
    summary.update(
        scenario=run.scenario.name,
        law=run.controller.law,
        repulsion=run.controller.repulsion_mode,
        engine=run.engine,
        gains={"kp": run.scenario.kp, "kv": run.scenario.kv, "k0": run.scenario.k0, "rho0": run.scenario.rho0},
        X_s=run.X_s.tolist(),
        X_d=run.X_d.tolist(),
        dt=run.scenario.dt,
        params=run.scenario.params.as_dict(),
    )
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def main(argv: list[str] | None = None) -> int:
    """The ``python -m mobman_pin.run`` command; returns its exit code (see ``EXIT_CODES``)."""
    ns = parser().parse_args(argv)
    try:
        scenario = load_scenario(ns.scenario) if ns.scenario else paper_scenario()
        changes: dict = {}
        if ns.duration is not None:
            changes["duration"] = ns.duration
        if ns.dt is not None:
            changes["dt"] = ns.dt
        if ns.kv is not None:
            changes["kv"] = Attractive.critical_damping(scenario.kp) if ns.kv == "critical" else ns.kv
        if ns.no_obstacles:
            changes["obstacles"] = ()
        scenario = scenario.replace(**changes)
        _writable_dir(ns.out, "--out")
        if ns.html:
            _writable_dir(ns.html.parent, "--html")
        if ns.meshcat or ns.html:
            from . import viewer  # fails early, with the install hint, if meshcat is missing

            viewer.require_meshcat()
        from .model import MobileManipulator
        from .pipeline import choose_engine

        robot = MobileManipulator.from_params(scenario.params)
        engine = choose_engine(ns.engine, robot)
        if engine == "compiled" and not _compiled_is_cached():
            print("compiling the engine (first run after an install only, about 15-30 s) ...", file=sys.stderr, flush=True)
        bar = None
        if not ns.quiet:
            from tqdm import tqdm

            # total: the simulated time [s]; no bar when stderr is not a terminal (disable=None)
            bar = tqdm(total=scenario.duration, unit="s", desc="simulating", leave=False, disable=None,
                       bar_format="{desc}: {percentage:3.0f}% |{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}]")  # fmt: skip

        def progress(k: int) -> None:
            if bar is not None:
                bar.update(k * scenario.dt - bar.n)

        run = run_scenario(scenario, law=ns.law, repulsion=ns.repulsion, progress=progress, robot=robot, engine=engine)
        if bar is not None:
            bar.total = bar.n = float(run.result.t[-1]) if len(run.result.t) else 0.0  # it ends where the run stopped
            bar.refresh()
            bar.close()
        write_outputs(run, ns.out)
        print(f"{scenario.name}: {run.result.message}")
        print(summary_table(run))
        print(f"wrote {ns.out}/")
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
