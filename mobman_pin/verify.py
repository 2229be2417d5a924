"""Pinocchio against the closed forms, term by term (``python -m mobman_pin.verify``).

Prints the worst relative error of every term of the public API over seeded
random states and parameter sets. The test suite runs the same comparison.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any

import numpy as np

from .closed_form import ClosedFormModel
from .dynamics.model import MobileManipulator
from .dynamics.params import PaperParams

#: term name -> the arguments it takes, built from (q, v, tau, qdot)
TERMS: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], tuple]] = {
    "mass_matrix": lambda q, v, t, qd: (q,),
    "nonlinear_effects": lambda q, v, t, qd: (q, qd),
    "gravity": lambda q, v, t, qd: (q,),
    "constraint_matrix": lambda q, v, t, qd: (q,),
    "S": lambda q, v, t, qd: (q,),
    "S_dot": lambda q, v, t, qd: (q, v),
    "B": lambda q, v, t, qd: (q,),
    "reduced_dynamics": lambda q, v, t, qd: (q, v),
    "forward_dynamics": lambda q, v, t, qd: (q, v, t),
    "end_effector": lambda q, v, t, qd: (q,),
    "output": lambda q, v, t, qd: (q,),
    "output_jacobian": lambda q, v, t, qd: (q,),
    "output_jacobian_dot": lambda q, v, t, qd: (q, v),
    "task_space_dynamics": lambda q, v, t, qd: (q, v),
    "kinetic_energy": lambda q, v, t, qd: (q, v),
    "potential_energy": lambda q, v, t, qd: (q,),
}


def evaluate(model: Any, name: str, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> dict[str, np.ndarray]:
    """Term ``name`` of ``model`` at (q, v, tau), as ``{field: array}`` ('' for plain arrays)."""
    out = getattr(model, name)(*TERMS[name](q, v, tau, model.drive.S(q) @ v))
    if isinstance(out, tuple) and hasattr(out, "_fields"):  # a NamedTuple
        return {f: np.atleast_1d(getattr(out, f)) for f in out._fields}  # a NamedTuple
    return {"": np.atleast_1d(out)}


def relative_error(a: np.ndarray, b: np.ndarray) -> float:
    """max|a - b| / max|b| (max|a| where b is zero)."""
    scale = float(np.max(np.abs(b)))
    return float(np.max(np.abs(a - b))) / scale if scale > 0 else float(np.max(np.abs(a)))


def random_params(rng: np.random.Generator, wheel_mass: bool = False) -> PaperParams:
    """A physically valid random parameter set (lengths 0.1-1.5 m, masses 0.5-50 kg; m_w 0.2-10 kg if ``wheel_mass``)."""
    l1, l2, l3 = rng.uniform(0.1, 1.5, 3)
    return PaperParams(
        R=rng.uniform(0.03, 0.4), D=rng.uniform(0.1, 0.8), d=rng.uniform(0.02, 0.6),
        l1=l1, l2=l2, l3=l3,
        r1=l1 * rng.uniform(0.05, 1.0), r2=l2 * rng.uniform(0.05, 1.0), r3=l3 * rng.uniform(0.05, 1.0),
        m0=rng.uniform(5.0, 50.0), m1=rng.uniform(0.5, 10.0), m2=rng.uniform(0.5, 10.0), m3=rng.uniform(0.5, 10.0),
        J0=rng.uniform(0.05, 3.0), J1=rng.uniform(0.005, 0.5), J2=rng.uniform(0.005, 0.5), J3=rng.uniform(0.005, 0.5),
        g=rng.uniform(0.0, 12.0), m_w=rng.uniform(0.2, 10.0) if wheel_mass else 0.0,
    )  # fmt: skip


def random_state(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q with every angle over its full range (-pi, pi], positions in +-10 m; v and tau ~ N(0, 2)."""
    q = np.concatenate([rng.uniform(-10.0, 10.0, 2), rng.uniform(-np.pi, np.pi, 4)])
    return q, rng.normal(0.0, 2.0, 5), rng.normal(0.0, 2.0, 5)


def compare(n_param_sets: int = 5, states_per_set: int = 250, seed: int = 2005) -> dict[str, float]:
    """Worst relative error per term, Pinocchio against the corrected closed forms.

    The first parameter set is the default; the others are random, every
    other one with massive wheels (m_w > 0). Every other set uses a
    look-ahead point different from C.
    """
    rng = np.random.default_rng(seed)
    sets = [PaperParams()] + [random_params(rng, wheel_mass=i % 2 == 1) for i in range(1, n_param_sets)]
    worst: dict[str, float] = {}
    for i, p in enumerate(sets):
        look = None if i % 2 == 0 else 0.5 * p.d + 0.3
        pin_model, cf = MobileManipulator.from_params(p, look_ahead=look), ClosedFormModel(p, look_ahead=look)
        for _ in range(states_per_set):
            q, v, tau = random_state(rng)
            for name in TERMS:
                a, b = evaluate(pin_model, name, q, v, tau), evaluate(cf, name, q, v, tau)
                for field in a:
                    key = f"{name}.{field}" if field else name
                    worst[key] = max(worst.get(key, 0.0), relative_error(a[field], b[field]))
    return worst


def main(argv: list[str] | None = None) -> int:
    """The ``python -m mobman_pin.verify`` command; returns its exit code (1 if a check fails)."""
    parser = argparse.ArgumentParser(prog="python -m mobman_pin.verify", description=__doc__.split("\n")[0])
    parser.add_argument("--sets", type=int, default=5, help="parameter sets (default 5)")
    parser.add_argument("--states", type=int, default=250, help="random states per set (default 250)")
    ns = parser.parse_args(argv)
    worst = compare(ns.sets, ns.states)
    print(f"Pinocchio vs corrected closed forms: {ns.sets} parameter sets x {ns.states} states")
    print(f"{'term':36s} worst relative error")
    for k, e in worst.items():
        print(f"{k:36s} {e:.2e}")
    return 0 if max(worst.values()) <= 1e-10 else 1


if __name__ == "__main__":
    sys.exit(main())
