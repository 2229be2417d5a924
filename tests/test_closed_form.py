"""The closed forms: generated file fresh, structure of the appendix's M, bad input."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from mobman_pin import ClosedFormModel, InputError, PaperParams, ParameterError
from mobman_pin.closed_form import _generated
from mobman_pin.verify import random_state

GEN = Path(_generated.__file__).with_name("_generate.py")


def test_generated_file_records_current_generator():
    """The checked-in code was produced by the checked-in generator (re-run it if this fails)."""
    assert _generated.GENERATOR_SHA256 == hashlib.sha256(GEN.read_bytes()).hexdigest()


@pytest.mark.slow
def test_generated_file_is_reproducible():
    """Re-derive everything with sympy (about 30 s: trigsimp of M's upper triangle, per variant) and compare the text."""
    sympy = pytest.importorskip("sympy")
    if sympy.__version__ != _generated.SYMPY_VERSION:
        pytest.skip(f"generated with sympy {_generated.SYMPY_VERSION}, this is {sympy.__version__}")
    from mobman_pin.closed_form import _generate

    assert _generate.generate() == Path(_generated.__file__).read_text()


def test_appendix_structure_of_M(closed, rng):
    """The appendix's claims on M hold: M_xx = M_yy = M0, M_xy = 0, M_th1th2 = M_th1th3 = 0."""
    p = closed.params
    for _ in range(50):
        q, _, _ = random_state(rng)
        M = closed.mass_matrix(q)
        assert M[0, 0] == pytest.approx(p.total_mass) and M[1, 1] == pytest.approx(p.total_mass)
        assert M[0, 1] == 0.0 and M[3, 4] == 0.0 and M[3, 5] == 0.0
        # M depends on (phi, th1, th2, th3) only, not on (x, y)
        q2 = q.copy()
        q2[:2] += rng.normal(size=2)
        np.testing.assert_array_equal(closed.mass_matrix(q2), M)


def test_V_is_quadratic_in_qdot(closed, rng):
    """V(q, qdot) is a quadratic form of qdot (the appendix's V_i = f3(th, phi) omits qdot)."""
    for _ in range(20):
        q, _, _ = random_state(rng)
        qd = rng.normal(size=6)
        np.testing.assert_allclose(closed.coriolis(q, 2.0 * qd), 4.0 * closed.coriolis(q, qd), rtol=1e-13, atol=1e-13)


def test_mass_matrix_is_hessian_of_kinetic_energy(closed, rng):
    for _ in range(20):
        q, v, _ = random_state(rng)
        qd = closed.S(q) @ v
        assert closed.kinetic_energy(q, v) == pytest.approx(0.5 * qd @ closed.mass_matrix(q) @ qd, rel=1e-13)


def test_bad_form_and_look_ahead():
    with pytest.raises(ParameterError) as err:
        ClosedFormModel(form="paper")
    assert str(err.value) == "form='paper' is not a closed form; choose one of ['corrected', 'printed', 'eq19']"
    with pytest.raises(ParameterError, match=r"look_ahead=0.0 is invalid"):
        ClosedFormModel(PaperParams(), look_ahead=0.0)


def test_bad_vectors(closed):
    with pytest.raises(InputError, match=r"^q must have shape \(6,\), got shape \(4,\)$"):
        closed.mass_matrix(np.zeros(4))
    with pytest.raises(InputError, match=r"^qdot must be finite, got nan at index 5$"):
        closed.coriolis(np.zeros(6), [0, 0, 0, 0, 0, np.nan])
