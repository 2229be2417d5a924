"""One sweep at a time per output folder: a lock file holding the owner's pid and host.

Two sweeps writing into one ``--out`` would both run every missing row (each
reads the folder before the other has written), so the second is refused.
The lock is ``<out>/.lock``, held with ``flock`` for as long as the sweep runs
and holding ``{"pid": ..., "host": ..., "started": ...}``. The kernel lets go
of an ``flock`` when its process ends, however it ends (SIGKILL, a crash), so a
lock left behind by a process that is gone is simply taken again (with a
:class:`~mobman_pin.SweepWarning` naming it), and two sweeps can never both
take over the same stale lock: the lock is a single system call, not a
check-then-replace. A holder removes the file while holding it, and a taker
checks that the file it locked is still the one at ``.lock``. A lock naming
another host cannot be checked and is never taken over; the message says which
file to delete.
"""

from __future__ import annotations

import fcntl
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


def _alive(pid: int) -> bool:
    """Whether a process ``pid`` exists on this host (one owned by another user counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _parse(text: str) -> dict | None:
    """A lock's content, or None if it is not a lock's."""
    try:
        owner = json.loads(text)
    except ValueError:
        return None
    if not isinstance(owner, dict) or not isinstance(owner.get("pid"), int) or not isinstance(owner.get("host"), str):
        return None
    return owner


def _owner(path: Path) -> dict | None:
    """The lock's content, or None if it is unreadable or not a lock."""
    try:
        return _parse(path.read_text())
    except OSError:
        return None


def _acquire(path: Path) -> int | None:
    """An open descriptor of ``path`` holding its exclusive ``flock``; None while another process holds it."""
    while True:
        try:
            fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o644)
        except IsADirectoryError:
            raise SweepError(f"{str(path)!r} is a folder, not a lock file; remove it (a sweep writes its lock there)") from None
        except OSError as exc:
            raise SweepError(f"cannot lock the output folder {str(path.parent)!r}: {exc.strerror or exc}") from exc
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return None
        except OSError as exc:
            os.close(fd)
            raise SweepError(f"cannot lock the output folder {str(path.parent)!r}: {exc.strerror or exc}") from exc
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)  # the holder removed the file as we opened it: lock the new one


def _read(fd: int) -> str:
    os.lseek(fd, 0, os.SEEK_SET)
    chunks = []
    while chunk := os.read(fd, 65536):
        chunks.append(chunk)
    return b"".join(chunks).decode("utf-8", "replace")


@contextmanager
def folder_lock(folder: str | Path) -> Iterator[Path]:
    """Hold ``<folder>/.lock`` for the duration of the block (``folder`` is created if missing).

    Raises:
        SweepError: another live sweep holds the lock (its pid and host are named), the lock is
            another host's, ``.lock`` is a folder, or the folder cannot be written.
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
    fd = _acquire(path)
    if fd is None:
        owner = _owner(path)
        if owner is not None and owner["host"] != host:
            raise SweepError(f"another sweep (pid {owner['pid']} on host {owner['host']!r}) holds {str(path)!r}; wait for it to end, "
                             "or choose another --out")  # fmt: skip
        who = f" (pid {owner['pid']} on this host)" if owner is not None else ""
        raise SweepError(f"another sweep{who} is writing into {str(folder)!r}; wait for it to end, or choose another --out")
    try:
        text = _read(fd)
        owner = _parse(text)
        if owner is not None and owner["host"] != host:
            raise SweepError(
                f"another sweep (pid {owner['pid']} on host {owner['host']!r}) holds {str(path)!r}; if it is no longer "
                "running, delete that file"
            )
        if owner is not None and owner["pid"] != os.getpid() and _alive(owner["pid"]):
            # alive, yet not holding the flock: a sweep of an older version (a lock made with O_EXCL), or a reused pid
            raise SweepError(
                f"another sweep (pid {owner['pid']} on this host) is writing into {str(folder)!r}; wait for it to end, "
                f"or choose another --out (if no sweep runs, delete {str(path)!r})"
            )
        if owner is not None:
            warnings.warn(f"taking over the lock of a sweep that is gone (pid {owner['pid']}) in {str(folder)!r}", SweepWarning, stacklevel=3)
        elif text.strip():
            warnings.warn(f"{str(path)!r} is not a lock file; replacing it", SweepWarning, stacklevel=3)
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, json.dumps({"pid": os.getpid(), "host": host, "started": time.time()}).encode())
    except BaseException:
        os.close(fd)
        raise
    try:
        yield path
    finally:
        try:
            path.unlink(missing_ok=True)  # while holding the flock: a taker that opened it sees it gone and retries
        finally:
            os.close(fd)
