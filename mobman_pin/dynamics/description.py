"""The robot description: render the packaged xacro to URDF without ROS.

The xacro file lives in the repository's top-level ``urdf/`` directory, which
the wheel ships as ``mobman_pin/urdf``. Rendering uses xacrodoc (no ROS), and
the result is validated with yourdfpy.

Command line (re-render the committed ``urdf/mobman.urdf`` with the defaults)::

    python -m mobman_pin.dynamics.description render
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import sys
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from xml.etree import ElementTree

from ..exceptions import DescriptionError
from .params import PaperParams
from .urdf import check_inertials, check_joints, check_shapes, check_tree

XACRO_NAME = "mobman.urdf.xacro"
URDF_NAME = "mobman.urdf"


def urdf_dir() -> Path:
    """The directory holding ``mobman.urdf.xacro`` and ``mobman.urdf``.

    In an installed wheel this is ``mobman_pin/urdf`` (package data); in a
    source checkout it is the repository's top-level ``urdf/``.
    """
    package = Path(__file__).resolve().parent.parent  # mobman_pin/
    candidates = (package / "urdf", package.parent / "urdf")
    for candidate in candidates:
        if (candidate / XACRO_NAME).is_file():
            return candidate
    raise DescriptionError(f"cannot find {XACRO_NAME}: looked in {candidates[0]} and in {candidates[1]}")


def xacro_path() -> Path:
    """Path of the packaged ``mobman.urdf.xacro``."""
    return urdf_dir() / XACRO_NAME


def default_urdf_path() -> Path:
    """Path of the packaged ``mobman.urdf``, rendered with :class:`PaperParams` defaults."""
    return urdf_dir() / URDF_NAME


def render_xacro(path: str | os.PathLike[str], args: dict[str, str] | None = None) -> str:
    """Render a xacro file to a URDF string, with ``args`` for its ``<xacro:arg>``s.

    Raises:
        DescriptionError: if the file is missing or does not compile; names the file.
    """
    path = Path(path)
    if not path.is_file():
        raise DescriptionError(f"xacro file not found: {path}")
    try:
        from xacrodoc import XacroDoc

        doc = XacroDoc.from_file(str(path), subargs=args or {}, walk_up=False)
        return doc.to_urdf_string()
    except Exception as exc:  # xacro raises a zoo of types; name the file
        raise DescriptionError(f"cannot render xacro file {path}: {exc}") from exc


def expand_xacro(path: str | os.PathLike[str], args: Mapping[str, object] | None = None,
                 package_dirs: Sequence[str | os.PathLike[str]] = ()) -> Path:  # fmt: skip
    """A user's xacro file expanded to a URDF file, without ROS (xacrodoc); returns the URDF's path.

    ``args`` set its ``<xacro:arg>`` values (as strings); ``$(find pkg)`` and ``package://`` are
    resolved through ``package_dirs`` first, then the folders above the file, so every mesh path of
    the result is absolute (``file://``) and the URDF can live anywhere: under the temporary folder
    (:data:`CACHE_FOLDER`), named after the xacro and the hash of its expansion, written atomically.

    Raises:
        DescriptionError: a missing file, a package not found (named, with the folders searched), or a
            xacro that does not expand (xacrodoc's message).
    """
    path = Path(path)
    if not path.is_file():
        raise DescriptionError(f"xacro file not found: {path}")
    from xacrodoc import XacroDoc, packages

    packages.reset()  # xacrodoc's package finder is module state: only this robot's folders
    dirs = [str(Path(d).resolve()) for d in package_dirs]
    if dirs:
        packages.look_in(dirs)
    try:
        doc = XacroDoc.from_file(str(path), subargs={str(k): str(v) for k, v in (args or {}).items()}, walk_up=True)
        text = doc.to_urdf_string(use_protocols=True)
    except Exception as exc:  # xacro raises a zoo of types (a package not found comes wrapped); name the file
        missing = re.search(r"Package not found: (\S+)", str(exc))
        if isinstance(exc, packages.PackageNotFoundError) or missing:
            name = missing.group(1) if missing else str(exc)
            raise DescriptionError(f"cannot expand xacro file {path}: package {name!r} not found (searched "
                                   f"{dirs or 'no --package-dir'} and the folders above the file; pass the folder that holds it "
                                   "with package_dirs= / --package-dir)") from None  # fmt: skip
        raise DescriptionError(f"cannot expand xacro file {path}: {exc}") from None
    return cached_urdf(text, f"{path.name}.")


def render(params: PaperParams | None = None) -> str:
    """The URDF text of the paper robot with ``params`` (defaults if None)."""
    params = PaperParams() if params is None else params
    args = {k: repr(v) for k, v in params.as_dict().items() if k != "g"}
    return render_xacro(xacro_path(), args)


def validate_urdf(path: str | os.PathLike[str]):
    """Load ``path`` with yourdfpy; return the ``yourdfpy.URDF``, or raise :class:`DescriptionError`."""
    path = Path(path)
    if not path.is_file():
        raise DescriptionError(f"URDF file not found: {path}")
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as exc:
        raise DescriptionError(f"malformed URDF file {path}: {exc}") from exc
    if root.tag != "robot":
        raise DescriptionError(f"malformed URDF file {path}: the root element is <{root.tag}>, expected <robot>")
    check_tree(root, path)
    check_joints(root, path)
    check_shapes(root, path)
    check_inertials(root, path)  # before any parser drops what it cannot read
    try:
        import yourdfpy

        robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    except Exception as exc:
        raise DescriptionError(f"malformed URDF file {path}: {exc}") from exc
    if not robot.validate():
        raise DescriptionError(f"URDF file {path} fails yourdfpy validation")
    return robot


#: where rendered URDFs of non-default parameters are kept, under the temp directory
CACHE_FOLDER = "mobman-pin-urdf"


def rendered_urdf(params: PaperParams | None = None) -> Path:
    """A URDF file of the paper robot with ``params``, which stays on disk.

    The defaults give the packaged ``mobman.urdf``; other parameters are
    rendered once into ``<tempdir>/mobman-pin-urdf/`` under a name that hashes the
    text, so the same parameters reuse the same file. (The folder's name is not
    an identifier: a ``mobman_pin`` folder in the temp directory would shadow
    the package for anyone running Python there.)
    """
    text = render(params)
    packaged = default_urdf_path()
    if packaged.is_file() and packaged.read_text() == text:
        return packaged
    return cached_urdf(text, "mobman_")


def cached_urdf(text: str, prefix: str) -> Path:
    """URDF ``text`` as a file under ``<tempdir>/`` :data:`CACHE_FOLDER`, named ``prefix`` + the hash of the text.

    Written atomically (parallel workers never read half a file); the same text reuses the same file.
    """
    folder = Path(tempfile.gettempdir()) / CACHE_FOLDER
    folder.mkdir(exist_ok=True)
    path = folder / f"{prefix}{hashlib.sha256(text.encode()).hexdigest()[:16]}.urdf"
    if not path.is_file() or path.read_text() != text:
        fd, name = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(name, path)
    return path


def main(argv: list[str] | None = None) -> int:
    """The ``python -m mobman_pin.dynamics.description`` command; returns its exit code."""
    parser = argparse.ArgumentParser(prog="python -m mobman_pin.dynamics.description", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("render", help="render the xacro with the default parameters")
    r.add_argument("--out", type=Path, default=None, help="output file (default: the packaged urdf/mobman.urdf)")
    ns = parser.parse_args(argv)
    out = ns.out if ns.out is not None else default_urdf_path()
    out.write_text(render())
    validate_urdf(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
