"""A sweep's output folder: its definition, and its rows in parts written as they finish.

Layout of ``folder``::

    sweep.json          the definition (scene spec, densities, variants, seed) and its hash
    rows/part-*.parquet one file per finished batch (or .csv), written atomically
    rows.parquet        every row, sorted by scene and variant (written at the end)
    corrupt/            parts that could not be read, moved aside (their rows run again)

A part is written by the client as soon as its batch is back, through a
temporary file and a rename, so a worker (or the client) that dies loses no
finished row, and a folder never holds half a part. Opening a folder whose
definition differs from the sweep's raises :class:`~mobman_pin.SweepError`
unless ``overwrite=True``; the scene count is not part of the definition,
so a sweep can be extended (``--scenes 1000`` after ``--scenes 200`` runs
800 more scenes per density pattern and keeps the first rows).

A part that cannot be read (garbage, empty, truncated, or columns other than
the sweep's) is moved to ``corrupt/`` with a :class:`~mobman_pin.SweepWarning`:
its rows count as not done, so the next run computes them again, and every
readable part is kept. A write that fails (a full disk, a read-only folder) is
a :class:`~mobman_pin.SweepError` naming the folder; the parts written before
it stay.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .. import strict_json
from ..exceptions import DependencyError, SweepError, SweepWarning

FORMATS = ("parquet", "csv")


def pandas():
    """The pandas module, or a DependencyError with the install hint."""
    try:
        import pandas as pd
    except ImportError as exc:  # pragma: no cover - pandas is in the sweep extra
        raise DependencyError("sweeps need pandas: pip install 'mobman-pin[sweep]' (or pip install pandas pyarrow)") from exc
    return pd


def definition_hash(definition: Mapping[str, Any]) -> str:
    """A stable 16-hex-digit hash of a JSON-ready definition."""
    text = json.dumps(definition, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class SweepStore:
    """The rows of one sweep definition in ``folder``."""

    def __init__(
        self, folder: str | Path, definition: Mapping[str, Any], fmt: str = "parquet", overwrite: bool = False,
        columns: Sequence[str] | None = None,
    ) -> None:  # fmt: skip
        if fmt not in FORMATS:
            raise SweepError(f"format={fmt!r}: expected one of {list(FORMATS)}")
        if fmt == "parquet":
            try:
                import pyarrow  # noqa: F401
            except ImportError as exc:  # pragma: no cover
                raise DependencyError("Parquet needs pyarrow: pip install pyarrow (or use --format csv)") from exc
        self.folder = Path(folder)
        self.fmt = fmt
        self.definition = dict(definition)
        #: a part whose columns are not these is corrupt (None: it needs "scene" and "variant" only)
        self.columns = None if columns is None else list(columns)
        self.hash = definition_hash(self.definition)
        self.rows_dir = self.folder / "rows"
        meta = self.folder / "sweep.json"
        if self.folder.exists() and not self.folder.is_dir():
            raise SweepError(f"the output {str(self.folder)!r} is a file, not a folder")
        if meta.is_file():
            try:
                old = json.loads(meta.read_text())
            except (OSError, ValueError) as exc:
                raise SweepError(f"{meta} is not a sweep definition ({exc}); pass overwrite (--overwrite) to start afresh") from exc
            if not isinstance(old, dict):
                raise SweepError(f"{meta} is not a sweep definition (a JSON {type(old).__name__}, not an object); pass overwrite "
                                 "(--overwrite) to start afresh")  # fmt: skip
            if old.get("hash") != self.hash or old.get("format") != fmt:
                if not overwrite:
                    raise SweepError(
                        f"{str(self.folder)!r} holds rows of a different sweep (definition {old.get('hash')!r}, format "
                        f"{old.get('format')!r}; this one is {self.hash!r}, {fmt!r}); choose another folder or pass "
                        "overwrite (--overwrite) to delete them"
                    )
                shutil.rmtree(self.rows_dir, ignore_errors=True)
                for name in ("rows.parquet", "rows.csv"):
                    (self.folder / name).unlink(missing_ok=True)
        elif self.rows_dir.is_dir() and any(self.rows_dir.iterdir()) and not overwrite:
            raise SweepError(f"{str(self.rows_dir)!r} holds rows without a sweep.json; pass overwrite (--overwrite) to delete them")
        try:
            self.rows_dir.mkdir(parents=True, exist_ok=True)
            tmp = meta.with_suffix(".tmp")
            tmp.write_text(strict_json.dumps({"hash": self.hash, "format": fmt, "definition": self.definition}, indent=2, sort_keys=True))
            os.replace(tmp, meta)
        except OSError as exc:
            raise SweepError(f"cannot write the sweep to {str(self.folder)!r}: {exc.strerror or exc}") from exc
        for stale in self.rows_dir.glob(".part-*.tmp"):  # a write interrupted in an earlier run (hidden: never a part)
            stale.unlink(missing_ok=True)
        self._parts = len(list(self.rows_dir.glob(f"part-*.{fmt}")))

    def _read_part(self, path: Path):
        """One part as a DataFrame; ValueError or OSError if it is not a part of this sweep."""
        pd = pandas()
        if self.fmt == "parquet":
            frame = pd.read_parquet(path)
        else:
            frame = pd.read_csv(path, keep_default_na=False, na_values=["nan", "NaN", ""])
        if self.columns is not None:
            wrong = list(frame.columns) != self.columns
        else:
            wrong = not {"scene", "variant"} <= set(frame.columns)
        if wrong:
            raise ValueError(f"its columns are not the sweep's: {list(frame.columns)[:4]}...")
        return frame

    def _set_aside(self, path: Path, why: Exception) -> None:
        """Move an unreadable part to ``corrupt/`` (never over another) and warn."""
        corrupt = self.folder / "corrupt"
        dest = corrupt / path.name
        n = 1
        while dest.exists():
            dest, n = corrupt / f"{path.stem}.{n}{path.suffix}", n + 1
        reason = str(why).strip().splitlines()[0] if str(why).strip() else type(why).__name__
        try:
            corrupt.mkdir(exist_ok=True)
            os.replace(path, dest)
        except OSError as exc:
            raise SweepError(f"{str(path)!r} cannot be read ({reason}) nor moved aside: {exc.strerror or exc}") from exc
        warnings.warn(f"{str(path)!r} cannot be read ({reason}); moved to {str(dest)!r}, its rows will run again", SweepWarning, stacklevel=3)

    def read(self):
        """Every row written so far, as a DataFrame sorted by scene and variant (empty if none).

        A part that cannot be read is moved to ``corrupt/`` with a warning, and its rows are not in the result.
        """
        pd = pandas()
        frames = []
        for p in sorted(self.rows_dir.glob(f"part-*.{self.fmt}")):
            try:
                frames.append(self._read_part(p))
            except (OSError, ValueError, KeyError) as exc:  # pyarrow's ArrowInvalid and pandas' ParserError are ValueErrors
                self._set_aside(p, exc)
        frames = [f for f in frames if len(f)]
        if not frames:
            return pd.DataFrame()
        rows = pd.concat(frames, ignore_index=True)
        rows = rows.drop_duplicates(subset=["scene", "variant"], keep="first")
        return rows.sort_values(["scene", "variant"], kind="stable").reset_index(drop=True)

    def done(self) -> set[tuple[int, str]]:
        """The (scene, variant) pairs already written."""
        rows = self.read()
        if not len(rows):
            return set()
        return {(int(s), str(v)) for s, v in zip(rows["scene"], rows["variant"], strict=True)}

    def write(self, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> Path:
        """Write one part (atomically) and return its path."""
        pd = pandas()
        frame = pd.DataFrame(list(rows), columns=list(columns))
        path = self.rows_dir / f"part-{self._parts + 1:06d}-{os.getpid()}.{self.fmt}"
        while path.exists():  # never over a part (numbers shift when one is set aside)
            self._parts += 1
            path = self.rows_dir / f"part-{self._parts + 1:06d}-{os.getpid()}.{self.fmt}"
        self._parts += 1
        self._write_atomically(frame, path)
        return path

    def consolidate(self) -> Path:
        """Write every row to one file, ``rows.parquet`` (or ``rows.csv``); return its path."""
        rows = self.read()
        path = self.folder / f"rows.{self.fmt}"
        self._write_atomically(rows, path)
        return path

    def _write_atomically(self, frame, path: Path) -> None:
        """Write ``frame`` to ``path`` through a hidden temporary file and a rename: never half a file."""
        tmp = path.parent / f".{path.name}.tmp"
        try:
            with open(tmp, "wb") as f:  # opened here: an OSError then carries the system's reason (strerror)
                if self.fmt == "parquet":
                    frame.to_parquet(f, index=False)
                else:
                    frame.to_csv(f, index=False)
            os.replace(tmp, path)
        except OSError as exc:
            raise SweepError(
                f"cannot write {str(path)!r}: {exc.strerror or exc}; the rows written before are kept, and the same "
                "command resumes"
            ) from exc
