"""JSON that every parser reads: non-finite numbers written as ``null``, never as a bare ``NaN`` or ``Infinity``.

Python's :mod:`json` writes ``NaN`` and ``Infinity`` by default, which is not JSON
(RFC 8259) and which strict parsers refuse. Every JSON file the package writes
goes through :func:`dumps`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np


def jsonable(obj: Any) -> Any:
    """``obj`` with NaN and +-inf floats replaced by None, numpy scalars and arrays as Python values (recursively)."""
    if isinstance(obj, float | np.floating):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer | np.bool_):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, Mapping):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    return obj


def dumps(obj: Any, **kwargs: Any) -> str:
    """:func:`json.dumps` of :func:`jsonable` ``(obj)``, refusing any non-finite number that is left."""
    return json.dumps(jsonable(obj), allow_nan=False, **kwargs)


__all__ = ["dumps", "jsonable"]
