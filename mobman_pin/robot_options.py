"""The command-line options that describe a robot from a URDF or xacro file, shared by ``run`` and ``sweep``.

:func:`add_robot_options` adds ``--wheel-joints``, ``--ee-frame``, ``--wheel-radius``,
``--xacro-arg``, ``--package-dir``, ``--lock`` and ``--free``; :func:`robot_table` turns
them (and the file) into a scenario's ``[robot]`` table (``docs/scenario.md``), and
:func:`merged_robot` merges them into a table a scenario file already has. Paths are
made absolute from where the user stands.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from .exceptions import ScenarioError

#: the options :func:`add_robot_options` adds, as a user types them (for messages)
OPTIONS = "--wheel-joints, --ee-frame, --wheel-radius, --xacro-arg, --package-dir, --lock and --free"


def positive(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def lock(text: str) -> tuple[str, float]:
    """An argparse type: ``JOINT=VALUE`` with a finite VALUE [rad or m]."""
    name, eq, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not eq or not name or not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"expected JOINT=VALUE with VALUE a number [rad or m], got {text!r}")
    return name, number


def xacro_arg(text: str) -> tuple[str, str]:
    """An argparse type: ``NAME=VALUE`` for a ``<xacro:arg>``."""
    name, eq, value = text.partition("=")
    if not eq or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name.strip(), value


def add_robot_options(p: argparse.ArgumentParser) -> None:
    """Add the options of a robot given as a file (see the module doc)."""
    p.add_argument("--wheel-joints", nargs=2, metavar=("RIGHT", "LEFT"), help="the wheel joints of a URDF file (default: the model's)")
    p.add_argument("--ee-frame", help="the end-effector frame of a URDF file (default: the model's)")
    p.add_argument("--xacro-arg", action="append", type=xacro_arg, metavar="NAME=VALUE",
                   help="a <xacro:arg> of a --robot FILE.xacro, repeatable (default: the xacro's own defaults)")  # fmt: skip
    p.add_argument("--wheel-radius", type=positive, metavar="M",
                   help="both wheels' radius [m] (default: each wheel's own, from its collision geometry; unequal wheels are modelled)")  # fmt: skip
    p.add_argument("--package-dir", action="append", type=Path, metavar="DIR",
                   help="a folder holding the URDF's package:// packages, repeatable (default: the URDF's folder and parents, ROS_PACKAGE_PATH)")  # fmt: skip
    p.add_argument("--lock", action="append", type=lock, metavar="JOINT=VALUE",
                   help="lock a joint at VALUE [rad or m], repeatable (default: casters, hands, mimic and unactuated joints)")  # fmt: skip
    p.add_argument("--free", action="append", metavar="JOINT", help="free a joint that is locked by default, repeatable")


def given(ns: argparse.Namespace) -> bool:
    """Whether any of :func:`add_robot_options`'s options was given."""
    return bool(ns.wheel_joints or ns.ee_frame or ns.wheel_radius or ns.xacro_arg or ns.package_dir or ns.lock or ns.free)


def package_dirs(dirs: list[Path]) -> list[str]:
    """The ``--package-dir`` folders, absolute from where the user stands; one that is no folder is refused."""
    for d in dirs:
        if not d.is_dir():
            raise ScenarioError(f"--package-dir {d}: {'is a file, not a folder' if d.exists() else 'no such folder'} "
                                f"(expected the folder that holds the URDF's packages)")  # fmt: skip
    return [str(d.resolve()) for d in dirs]


def robot_table(file: str, ns: argparse.Namespace) -> dict[str, Any]:
    """The ``[robot]`` table of a URDF or xacro ``file`` (absolute from here) with the options given."""
    return merged_robot({"urdf": str(Path(file).resolve())}, ns)


def merged_robot(table: object, ns: argparse.Namespace) -> Any:
    """A ``[robot]`` table with the command line's robot options merged in: they win where both say.

    ``--lock`` adds to (or replaces) ``locked_joints``, ``--free`` to ``free_joints`` (a joint it frees leaves
    ``locked_joints``), ``--package-dir`` and ``--xacro-arg`` add; ``--wheel-joints``, ``--ee-frame`` and
    ``--wheel-radius`` replace the file's. Everything else of the table (``wheel_effort``...) stays.
    """
    if not isinstance(table, dict):
        return table  # the scenario reader refuses it, naming the field
    both = sorted(set(dict(ns.lock or [])) & set(ns.free or []))
    if both:
        raise ScenarioError(f"--lock and --free both name {both[0]!r}: lock it at a value or free it, not both")
    out = dict(table)
    if ns.wheel_joints:
        out["wheel_joints"] = list(ns.wheel_joints)
    if ns.ee_frame:
        out["ee_frame"] = ns.ee_frame
    if ns.wheel_radius:
        out["wheel_radius"] = ns.wheel_radius
    if ns.xacro_arg:
        out["xacro_args"] = {**dict(out.get("xacro_args", {})), **dict(ns.xacro_arg)}
    if ns.lock:
        out["locked_joints"] = {**dict(out.get("locked_joints", {})), **dict(ns.lock)}
    if ns.free:
        freed = set(ns.free)
        known = set(out.get("free_joints", []))
        out["free_joints"] = [*out.get("free_joints", []), *[j for j in dict.fromkeys(ns.free) if j not in known]]
        out["locked_joints"] = {k: v for k, v in dict(out.get("locked_joints", {})).items() if k not in freed}
    if ns.package_dir:
        out["package_dirs"] = [*out.get("package_dirs", []), *package_dirs(ns.package_dir)]
    return out


__all__ = ["OPTIONS", "add_robot_options", "given", "lock", "merged_robot", "package_dirs", "positive", "robot_table", "xacro_arg"]
