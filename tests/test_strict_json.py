"""Every JSON file the package writes is JSON: non-finite numbers as null."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mobman_pin import strict_json


def test_non_finite_numbers_become_null_and_numpy_values_plain():
    got = strict_json.dumps({"a": float("nan"), "b": [np.inf, 1.5], "c": np.float64(-np.inf), "d": np.array([np.nan, 2.0]),
                             "e": np.int64(3), "f": (np.bool_(True), "x")})  # fmt: skip
    assert got == '{"a": null, "b": [null, 1.5], "c": null, "d": [null, 2.0], "e": 3, "f": [true, "x"]}'
    assert json.loads(got, parse_constant=lambda t: pytest.fail(f"{t} in strict JSON")) == json.loads(got)
