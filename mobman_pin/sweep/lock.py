"""One sweep at a time per output folder: a lock file holding the owner's pid and host.

Two sweeps writing into one ``--out`` would both run every missing row (each
reads the folder before the other has written), so the second is refused.
The lock is ``<out>/.lock``, created with ``O_EXCL`` (atomic on a local file
system), holding ``{"pid": ..., "host": ..., "started": ...}``. It is removed
when the sweep ends, however it ends, except on SIGKILL or a power cut: a lock
left behind by a process that is gone (same host, pid not alive) is taken over
with a :class:`~mobman_pin.SweepWarning`. A lock from another host cannot be
checked and is never taken over; the message says which file to delete.
"""

from __future__ import annotations

import json
import os
import socket
import time
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..exceptions import SweepError, SweepWarning

LOCK_NAME = ".lock"

#: a lock file that cannot be read yet may be one being written: it counts as held for this long [s]
FRESH = 10.0


def _alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this host (one owned by another user counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _owner(path: Path) -> dict | None:
    """The lock's content, or None if it is unreadable or not a lock."""
    try:
        owner = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(owner, dict) or not isinstance(owner.get("pid"), int) or not isinstance(owner.get("host"), str):
        return None
    return owner


def _create(path: Path) -> bool:
    """Create the lock with this process as owner; False if it exists."""
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return False
    except OSError as exc:
        raise SweepError(f"cannot lock the output folder {str(path.parent)!r}: {exc.strerror or exc}") from exc
    with os.fdopen(fd, "w") as f:
        json.dump({"pid": os.getpid(), "host": socket.gethostname(), "started": time.time()}, f)
    return True


@contextmanager
def folder_lock(folder: str | Path) -> Iterator[Path]:
    """Hold ``<folder>/.lock`` for the duration of the block (``folder`` is created if missing).

    Raises:
        SweepError: another live sweep holds the lock (its pid and host are named), the lock is
            another host's, or the folder cannot be written.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise SweepError(f"the output {str(folder)!r} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepError(f"cannot create the output folder {str(folder)!r}: {exc.strerror or exc}") from exc
    path = folder / LOCK_NAME
    host = socket.gethostname()
    for _ in range(3):
        if _create(path):
            break
        owner = _owner(path)
        if owner is None:
            try:
                age = time.time() - path.stat().st_mtime
            except FileNotFoundError:
                continue  # released meanwhile: try again
            if age < FRESH:
                raise SweepError(f"{str(path)!r} is being written by another sweep; try again in a few seconds")
            warnings.warn(f"{str(path)!r} is not a lock file; replacing it", SweepWarning, stacklevel=3)
        elif owner["host"] != host:
            raise SweepError(
                f"another sweep (pid {owner['pid']} on host {owner['host']!r}) holds {str(path)!r}; if it is no longer "
                "running, delete that file"
            )
        elif _alive(owner["pid"]):
            raise SweepError(
                f"another sweep (pid {owner['pid']} on this host) is writing into {str(folder)!r}; wait for it to end, "
                "or choose another --out"
            )
        else:
            warnings.warn(
                f"taking over the lock of a sweep that is gone (pid {owner['pid']}) in {str(folder)!r}", SweepWarning, stacklevel=3
            )
        path.unlink(missing_ok=True)
    else:
        raise SweepError(f"cannot take the lock {str(path)!r}: other processes keep taking it")
    try:
        yield path
    finally:
        owner = _owner(path)
        if owner is not None and owner["pid"] == os.getpid() and owner["host"] == host:
            path.unlink(missing_ok=True)
