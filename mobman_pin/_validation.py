"""Argument checks shared by every public function: shapes and finiteness."""

from __future__ import annotations

import numpy as np

from .exceptions import InputError


def as_vector(name: str, value: object, size: int) -> np.ndarray:
    """Return ``value`` as a finite float vector of length ``size``.

    Raises:
        InputError: if the shape is not ``(size,)`` or an entry is NaN/inf.
    """
    try:
        raw = np.asarray(value)
        if raw.dtype.kind not in "biuf":  # strings, objects, complex: refused, not converted
            raise TypeError(raw.dtype)
        arr = raw.astype(float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a numeric vector of shape ({size},), got {value!r}") from exc
    if arr.shape != (size,):
        raise InputError(f"{name} must have shape ({size},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = [int(i) for i in np.flatnonzero(~np.isfinite(arr))]
        raise InputError(f"{name} must be finite, got {arr[bad[0]]} at index {bad[0]}")
    return arr


def as_rows(name: str, value: object, size: int, n: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite float array of shape (N, size) (N = ``n`` when given).

    Raises:
        InputError: if the shape is wrong or an entry is NaN/inf (naming the first such row and column).
    """
    try:
        raw = np.asarray(value)
        if raw.dtype.kind not in "biuf":
            raise TypeError(raw.dtype)
        arr = np.ascontiguousarray(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a numeric array of shape (N, {size}), got {value!r}") from exc
    want = f"({'N' if n is None else n}, {size})"
    if arr.ndim != 2 or arr.shape[1] != size or (n is not None and arr.shape[0] != n):
        raise InputError(f"{name} must have shape {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        r, c = (int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise InputError(f"{name} must be finite, got {arr[r, c]} at row {r}, column {c}")
    return arr


def as_positive(name: str, value: object) -> float:
    """Return ``value`` as a finite float > 0, or raise :class:`InputError`."""
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a positive number, got {value!r}") from exc
    if not np.isfinite(x) or x <= 0.0:
        raise InputError(f"{name} must be a positive finite number, got {x!r}")
    return x


def is_number(value: object) -> bool:
    """Whether ``value`` is a real number (an int, a float or a numpy scalar of either; a bool is not)."""
    return not isinstance(value, bool) and isinstance(value, int | float | np.floating | np.integer)
