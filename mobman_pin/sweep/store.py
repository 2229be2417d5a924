"""A sweep's output folder: its definition, and its rows in parts written as they finish.

Layout of ``folder``::

    sweep.json          the definition (scene spec, densities, variants, seed) and its hash
    rows/part-*.parquet one file per finished batch (or .csv), written atomically
    rows.parquet        every row, sorted by scene and variant (written at the end)

A part is written by the client as soon as its batch is back, through a
temporary file and a rename, so a worker (or the client) that dies loses no
finished row, and a folder never holds half a part. Opening a folder whose
definition differs from the sweep's raises :class:`~mobman_pin.SweepError`
unless ``overwrite=True``; the scene count is not part of the definition,
so a sweep can be extended (``--scenes 1000`` after ``--scenes 200`` runs
800 more scenes per density pattern and keeps the first rows).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .. import strict_json
from ..exceptions import DependencyError, SweepError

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

    def __init__(self, folder: str | Path, definition: Mapping[str, Any], fmt: str = "parquet", overwrite: bool = False) -> None:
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

    def read(self):
        """Every row written so far, as a DataFrame sorted by scene and variant (empty if none)."""
        pd = pandas()
        parts = sorted(self.rows_dir.glob(f"part-*.{self.fmt}"))
        frames = [pd.read_parquet(p) if self.fmt == "parquet" else pd.read_csv(p, keep_default_na=False, na_values=["nan", "NaN", ""]) for p in parts]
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
        self._parts += 1
        path = self.rows_dir / f"part-{self._parts:06d}-{os.getpid()}.{self.fmt}"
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
        if self.fmt == "parquet":
            frame.to_parquet(tmp, index=False)
        else:
            frame.to_csv(tmp, index=False)
        os.replace(tmp, path)
