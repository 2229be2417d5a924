"""Shared fixtures: the paper robot, seeded random states and parameter sets."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from mobman_pin import ClosedFormModel, MobileManipulator

# the benchmarks' shared modules (compiled_paper: the obstacle-free compiled references) import as top-level modules
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))


@pytest.fixture(scope="session")
def robot() -> MobileManipulator:
    return MobileManipulator.from_params()


@pytest.fixture(scope="session")
def closed() -> ClosedFormModel:
    return ClosedFormModel()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20051206)
