"""Output files that never replace an input, and that are either whole or absent.

A command checks its outputs with :func:`check_clashes` before it simulates: an
output that is an input (the scenario file, the URDF, a mesh) or another output,
by path, by a symlink to it or by inode (a hard link), is refused. Each file is
then written by :func:`write_file`: to a hidden temporary name in the same
folder, renamed into place once complete, so that a full disk, a quota or a
signal leaves the previous file (or none), never half of one.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

from .exceptions import OutputError


def _keys(path: Path) -> list[object]:
    """What makes two names the same file: the path with every symlink resolved, and (dev, inode) if it exists."""
    keys: list[object] = [str(path.resolve())]
    try:
        st = os.stat(path)
    except OSError:
        return keys
    return [*keys, (st.st_dev, st.st_ino)]


def check_clashes(outputs: Sequence[tuple[str, Path]], inputs: Mapping[str, Path | Iterable[Path]]) -> None:
    """Refuse an output that is an input or another output (same path, a symlink to it, or a hard link).

    ``outputs``: (the option that names it, its path), in the order written: ``("--out", out /
    "summary.json")``, ``("--html", page)``; a later one that clashes with an earlier one is named.
    ``inputs``: what each input is (``"the scenario file"``) -> its path, or several paths (meshes).

    Raises:
        OutputError: naming the output, the file it would replace, and what to do.
    """
    seen: dict[object, str] = {}
    for what, paths in inputs.items():
        for p in [paths] if isinstance(paths, Path) else paths:
            for key in _keys(Path(p)):
                seen.setdefault(key, what)
    for what, path in outputs:
        keys = _keys(path)
        for key in keys:
            if key in seen:
                raise OutputError(path, f"is {seen[key]}; writing there would replace it: choose another file", what=what)
        for key in keys:
            seen[key] = f"{path.name}, which {what} writes too"


def write_file(path: Path, write: Callable[[Path], object]) -> None:
    """``write(tmp)`` a file to a temporary name beside ``path``, then rename it onto ``path``.

    The temporary name keeps the suffix (matplotlib and numpy choose the format by it). Whatever
    stops the write (an OSError, a signal), the temporary file is removed and ``path`` is as it was;
    a symlink at ``path`` is replaced, its target never written.

    Raises:
        OutputError: the write failed; names ``path`` and the system's reason.
    """
    tmp = path.with_name(f".{path.stem}.partial-{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(path, f"could not be written: {exc.strerror or exc}") from None
    finally:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass


__all__ = ["check_clashes", "write_file"]
