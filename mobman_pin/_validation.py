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


def as_positive(name: str, value: object) -> float:
    """Return ``value`` as a finite float > 0, or raise :class:`InputError`."""
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a positive number, got {value!r}") from exc
    if not np.isfinite(x) or x <= 0.0:
        raise InputError(f"{name} must be a positive finite number, got {x!r}")
    return x
