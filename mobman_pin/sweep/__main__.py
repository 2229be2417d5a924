"""Random scenes x planner variants, each simulated to its outcome (``python -m mobman_pin.sweep``).

Writes into ``--out`` (default ``sweep/``): ``sweep.json`` (the definition),
``rows/`` (one part per finished batch) and ``rows.parquet`` (every row),
``summary.csv`` and ``summary.md`` (outcome rates with 95 % Wilson intervals
per variant and density), ``success_vs_density.png`` and, when two gains are
swept, ``outcome_map.png``. Run it again to resume: rows already in the
folder are not run again.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import robot_options
from ..console import check_argument_count, one_line_warnings
from ..exceptions import MobmanError, ScenarioError
from .api import run_sweep
from .backends import BACKENDS
from .report import markdown, summary, write_report
from .scenes import SCENE_KINDS, SceneSpec, robot_kind
from .store import FORMATS
from .variants import VARIANT_FIELDS, parse_vary, variant_grid

#: the variants when no --vary is given: the README's study
DEFAULT_VARY = ("repulsion=whole-body,paper", "kv=2,critical")
DEFAULT_SET = ("limits=false", "escape=none")

EXIT_CODES = """exit status:
  0  every run of the sweep has a row (whatever its outcome)
  1  some runs were lost (their worker died three times); they are error rows
  2  bad input (option, density, variant, output folder, scheduler), a folder another sweep holds or that
     cannot be written, or a missing dependency
  130  interrupted (Ctrl-C); the rows written so far are kept, the same command resumes"""


def _floats(text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from None


def parser() -> argparse.ArgumentParser:
    """The command line of ``python -m mobman_pin.sweep``."""
    p = argparse.ArgumentParser(
        prog="python -m mobman_pin.sweep", description=__doc__.split("\n")[0], epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    d = SceneSpec()
    p.add_argument("--scenes", type=int, default=200, help="scenes, spread evenly over the densities (default 200)")
    p.add_argument("--robot", default=d.robot,
                   help=f"a named robot (paper, tiago, stretch, albert), a scenario file (its [robot], start and goal joints are the "
                        f"scenes' template) or a URDF or xacro file with the options below (default {d.robot})")  # fmt: skip
    robot_options.add_robot_options(p)
    p.add_argument("--densities", type=_floats, default=[0.05, 0.15, 0.3], help="obstacles per m^2 of the corridor, in [0, 2] (default 0.05,0.15,0.3)")
    p.add_argument("--vary", action="append", metavar="FIELD=V1,V2", help=f"a swept variant field, repeatable; fields {list(VARIANT_FIELDS)} (default: {' '.join(DEFAULT_VARY)})")
    p.add_argument("--set", action="append", metavar="FIELD=V", help=f"a variant field held for every variant, repeatable (default: {' '.join(DEFAULT_SET)} with the default --vary, else none)")
    p.add_argument("--seed", type=int, default=0, help="scene i has seed SEED + i (default 0)")
    p.add_argument("--duration", type=float, default=d.duration, help=f"simulated time per run [s] (default {d.duration:g})")
    p.add_argument("--dt", type=float, default=d.dt, help=f"integration step [s] (default {d.dt:g})")
    p.add_argument("--scanned", type=float, default=d.scanned, help=f"probability that an obstacle is only partly scanned (default {d.scanned:g})")
    p.add_argument("--kinds", default=",".join(d.kinds), help=f"obstacle kinds, from {list(SCENE_KINDS)} (default all)")
    p.add_argument("--backend", choices=BACKENDS, default="pool", help="pool: local processes (default); dask: a Dask cluster")
    p.add_argument("--scheduler", help="the address of a Dask scheduler you trust (default: a LocalCluster on 127.0.0.1)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: every core)")
    p.add_argument("--batch", type=int, default=None, help="runs per scheduled task (default: about 8 tasks per worker, at most 16 runs)")
    p.add_argument("--format", choices=FORMATS, default="parquet", help="row files: parquet (default) or csv")
    p.add_argument("--out", type=Path, default=Path("sweep"), help="output folder (default sweep/)")
    p.add_argument("--overwrite", action="store_true", help="delete rows of a different sweep definition in --out (default: refuse)")
    p.add_argument("--quiet", action="store_true", help="no progress bar (none either when the output is not a terminal)")
    return p


def _robot(ns: argparse.Namespace) -> tuple[str, dict | None]:
    """(SceneSpec.robot, SceneSpec.robot_table) of ``--robot`` and the robot options; files absolute from here."""
    kind = robot_kind(ns.robot)
    if kind in ("scenario", "description") and not Path(ns.robot).is_file():
        where = Path(ns.robot).resolve()
        raise ScenarioError(f"--robot {ns.robot}: {'is a folder' if where.is_dir() else 'no such file'} (looked for {where})")
    if kind == "description":
        table = robot_options.robot_table(ns.robot, ns)
        return table.pop("urdf"), table
    if robot_options.given(ns):
        table_of = "its [robot] table" if kind == "scenario" else "a scenario file's [robot] table (--robot FILE.toml)"
        raise ScenarioError(f"{robot_options.OPTIONS} describe a robot given as a URDF or xacro file; for --robot {ns.robot}, put them "
                            f"in {table_of}")  # fmt: skip
    return (str(Path(ns.robot).resolve()) if kind == "scenario" else ns.robot), None


def main(argv: list[str] | None = None) -> int:
    """The ``python -m mobman_pin.sweep`` command; returns its exit code (see ``EXIT_CODES``)."""
    check_argument_count("python -m mobman_pin.sweep", argv)
    ns = parser().parse_args(argv)
    with one_line_warnings():
        return _main(ns)


def _main(ns: argparse.Namespace) -> int:
    try:
        vary = parse_vary(ns.vary or list(DEFAULT_VARY))
        held = parse_vary(ns.set or (list(DEFAULT_SET) if ns.vary is None else []))
        for name, values in held.items():
            if len(values) != 1:
                raise ScenarioError(f"--set {name}: expected one value, got {values}")
            if name in vary:
                raise ScenarioError(f"variant field {name!r} is both swept (--vary) and held (--set)")
        variants = variant_grid(vary, {k: v[0] for k, v in held.items()})
        robot, table = _robot(ns)
        spec = SceneSpec(
            robot=robot, robot_table=table, duration=ns.duration, dt=ns.dt, scanned=ns.scanned,
            kinds=tuple(k.strip() for k in ns.kinds.split(",") if k.strip()), density=ns.densities[0] if ns.densities else 0.0,
        )  # fmt: skip
        bar = None
        if not ns.quiet:
            from tqdm import tqdm

            bar = tqdm(total=0, unit="run", desc="sweeping", leave=False, disable=None)

        def progress(done: int, total: int) -> None:
            if bar is not None:
                bar.total = total
                bar.update(done - bar.n)

        result = run_sweep(
            scenes=ns.scenes, out=ns.out, spec=spec, densities=ns.densities, variants=variants, seed=ns.seed,
            backend=ns.backend, workers=ns.workers, scheduler=ns.scheduler, batch=ns.batch, fmt=ns.format,
            overwrite=ns.overwrite, progress=progress,
        )  # fmt: skip
        if bar is not None:
            bar.close()
        files = write_report(result.rows, result.folder)
    except MobmanError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"error: interrupted; the rows written so far are kept in {ns.out}/: run the same command to resume", file=sys.stderr)
        return 130
    print(markdown(summary(result.rows)))
    rate = f"{result.ran / result.elapsed:.2f} runs/s" if result.elapsed > 0 and result.ran else "nothing to run"
    print(
        f"ran {result.ran} runs ({result.skipped} already done) in {result.elapsed:.1f} s on {result.workers} "
        f"{result.backend} workers: {rate}, scheduling overhead {100 * result.overhead:.1f} %"
    )
    print(f"wrote {result.folder}/: " + ", ".join(sorted(files)))
    if result.lost:
        print(f"error: {result.lost} runs were lost (their worker died); they are error rows", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
