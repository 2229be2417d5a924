"""Generator of the closed-form dynamics (a development tool; needs sympy).

Derives, from the paper's energies (eq. 16-20) and output (eq. 4-5), the mass
matrix M(q) = d^2 T / dqdot^2, the Coriolis/centrifugal vector V(q, qdot) by
Christoffel symbols, the gravity vector G(q) = dU/dq, and the output X, its
Jacobian dX/dq and that Jacobian's time derivative, and writes them as plain
Python (``math`` and ``numpy`` only) with common subexpressions eliminated.

Variants:

* ``corrected``: eq. 18 with l2 in y_3, eq. 19 with the z-velocities of links 2
  and 3, eq. 4 with sin(phi + th1) in y_A, dU/dth2 as the derivative of eq. 20.
* ``eq19``: as printed in eq. 19 only (z-velocities omitted), the rest corrected.
* ``printed``: every misprint as printed (eq. 4, eq. 18, eq. 19, dU/dth2).

Regenerate (the tests fail when the checked-in file is stale)::

    python -m mobman_pin.closed_form._generate
"""

from __future__ import annotations

import functools
import hashlib
import sys
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from ..dynamics.params import PARAM_ORDER, WHEEL_WIDTH_RATIO

PARAMS = PARAM_ORDER  # the order of p, defined once in params.py
TARGET = Path(__file__).with_name("_generated.py")

q = sp.symbols("q0:6", real=True)
qd = sp.symbols("qd0:6", real=True)
v = sp.symbols("v0:5", real=True)
P = dict(zip(PARAMS, sp.symbols(PARAMS, real=True), strict=True))
L = sp.Symbol("L", real=True)


@functools.cache
def _model(variant: str) -> Mapping[str, sp.Matrix]:  # cached (read-only): generate() reads "corrected" three times
    x, y, phi, t1, t2, t3 = q
    d, l1, l2, l3, r1, r2, r3 = (P[k] for k in ("d", "l1", "l2", "l3", "r1", "r2", "r3"))
    m0, m1, m2, m3, J0, J1, J2, J3, g = (P[k] for k in ("m0", "m1", "m2", "m3", "J0", "J1", "J2", "J3", "g"))
    R, D, m_w = P["R"], P["D"], P["m_w"]
    a = phi + t1
    xC, yC = x + d * sp.cos(phi), y + d * sp.sin(phi)
    # eq. 16-18 (centres of mass); eq. 18 prints r2 where l2 is meant in y_3
    y3_l2 = r2 if variant == "printed" else l2
    p1 = (xC, yC, r1)
    p2 = (xC + r2 * sp.cos(t2) * sp.cos(a), yC + r2 * sp.cos(t2) * sp.sin(a), l1 + r2 * sp.sin(t2))
    p3 = (
        xC + (l2 * sp.cos(t2) + r3 * sp.cos(t2 + t3)) * sp.cos(a),
        yC + (y3_l2 * sp.cos(t2) + r3 * sp.cos(t2 + t3)) * sp.sin(a),
        l1 + l2 * sp.sin(t2) + r3 * sp.sin(t2 + t3),
    )

    def vel(p):
        return [sum(sp.diff(c, qi) * qdi for qi, qdi in zip(q, qd, strict=True)) for c in p]

    vC, v1, v2, v3 = vel((xC, yC, 0)), vel(p1), vel(p2), vel(p3)
    with_z = variant == "corrected"
    sq = lambda v: v[0] ** 2 + v[1] ** 2 + (v[2] ** 2 if with_z else 0)  # noqa: E731
    wa = qd[2] + qd[3]
    T = (
        m0 * (vC[0] ** 2 + vC[1] ** 2) / 2
        + J0 * qd[2] ** 2 / 2
        + m1 * (v1[0] ** 2 + v1[1] ** 2) / 2
        + J1 * wa**2 / 2
        + m2 * sq(v2) / 2
        + J2 * (wa**2 + qd[4] ** 2) / 2
        + m3 * sq(v3) / 2
        + J3 * (wa**2 + (qd[4] + qd[5]) ** 2) / 2
    )  # eq. 19
    # the wheels (not in the paper): two masses m_w at P +- D across the heading, each with its
    # diametral inertia about the vertical; their spin inertia acts on the wheel rates, outside q
    w_w = WHEEL_WIDTH_RATIO * R
    T += m_w * (qd[0] ** 2 + qd[1] ** 2) + (m_w * D**2 + m_w * (3 * R**2 + w_w**2) / 12) * qd[2] ** 2
    U = m1 * g * r1 + m2 * g * (l1 + r2 * sp.sin(t2)) + m3 * g * (l1 + l2 * sp.sin(t2) + r3 * sp.sin(t2 + t3))  # eq. 20
    # the Hessian is symmetric: trigsimp (nearly all of the generator's time) runs on the upper triangle
    upper = {(i, j): sp.trigsimp(sp.expand(sp.diff(T, qd[i], qd[j]))) for i in range(6) for j in range(i, 6)}
    M = sp.Matrix(6, 6, lambda i, j: upper[min(i, j), max(i, j)])
    # Christoffel symbols of the first kind: V_i = sum_jk G_ijk qd_j qd_k
    V = []
    for i in range(6):
        vi = 0
        for j in range(6):
            for k in range(6):
                c = (sp.diff(M[i, j], q[k]) + sp.diff(M[i, k], q[j]) - sp.diff(M[j, k], q[i])) / 2
                if c != 0:
                    vi += c * qd[j] * qd[k]
        V.append(vi)
    G = [sp.diff(U, qi) for qi in q]
    if variant == "printed":  # the appendix's dU/dth2 has a stray r3 cos(th2 + th3) term
        G[4] = m2 * g * r2 * sp.cos(t2) + m3 * g * (l2 * sp.cos(t2) + r3 * sp.cos(t2 + t3)) + r3 * sp.cos(t2 + t3)
    # eq. 4 (the printed y_A has cos(phi + th1) in the l2 term) and the look-ahead point
    yA_l2 = sp.cos(a) if variant == "printed" else sp.sin(a)
    X = sp.Matrix(
        [
            xC + l2 * sp.cos(t2) * sp.cos(a) + l3 * sp.cos(t2 + t3) * sp.cos(a),
            yC + l2 * sp.cos(t2) * yA_l2 + l3 * sp.cos(t2 + t3) * sp.sin(a),
            l1 + l2 * sp.sin(t2) + l3 * sp.sin(t2 + t3),
            x + L * sp.cos(phi),
            y + L * sp.sin(phi),
        ]
    )
    Jq = X.jacobian(sp.Matrix(q))
    dJq = sp.zeros(5, 6)
    for k in range(6):
        dJq += sp.diff(Jq, q[k]) * qd[k]
    return MappingProxyType({
        "M": M,
        "V": sp.Matrix(V),
        "G": sp.Matrix(G),
        "T": sp.Matrix([T]),
        "U": sp.Matrix([U]),
        "X": X,
        "Jq": Jq,
        "dJq": dJq,
        "com": sp.Matrix([list(p1), list(p2), list(p3)]),
    })


def _emit(name: str, args: str, exprs: sp.Matrix, doc: str, uses: set[str]) -> str:
    flat = list(exprs)
    reps, reduced = sp.cse(flat, symbols=sp.numbered_symbols("t"), optimizations="basic")
    printer = PythonCodePrinter({"fully_qualified_modules": True, "standard": "python3"})
    lines = [f"def {name}({args}):", f'    """{doc}"""']
    used = set()
    for s in exprs.free_symbols | {s for _, e in reps for s in e.free_symbols}:
        used.add(str(s))
    plist = [k for k in PARAMS if k in used]
    if plist:
        lines.append(f"    {', '.join(PARAMS)} = p")
    for i in range(6):
        if f"q{i}" in used:
            lines.append(f"    q{i} = q[{i}]")
        if f"qd{i}" in used and "qd" in uses:
            lines.append(f"    qd{i} = qd[{i}]")
    for sym, e in reps:
        lines.append(f"    {sym} = {printer.doprint(e)}")
    rows, cols = exprs.shape
    if cols == 1 and rows == 1:
        lines.append(f"    return {printer.doprint(reduced[0])}")
    else:
        shape = f"({rows},)" if cols == 1 else f"({rows}, {cols})"
        lines.append(f"    out = np.zeros({shape})")
        for idx, e in enumerate(reduced):
            if e == 0:
                continue
            i, j = divmod(idx, cols)
            key = f"{i}" if cols == 1 else f"{i}, {j}"
            lines.append(f"    out[{key}] = {printer.doprint(e)}")
        lines.append("    return out")
    return "\n".join(lines).replace("math.", "_m.") + "\n"


def _reduced(variant: str) -> dict[str, sp.Matrix]:
    """Eq. 7's terms in the reduced velocities v = (wheel rates, joint rates), and X, J = (dX/dq) S, Jdot v.

    Mbar = S^T M S + the wheels' spin inertia, Vbar = S^T (M Sdot v + V(q, S v)), Gbar = S^T G, with
    S of eq. 3. The platform's symmetry (a rotation and translation of the plane leaves the reduced
    energies unchanged) removes x, y and phi from them: they are written at x = y = phi = 0.
    """
    e = _model(variant)
    R, D, m_w = P["R"], P["D"], P["m_w"]
    a, k = R / 2, R / (2 * D)
    c, s = sp.cos(q[2]), sp.sin(q[2])
    S = sp.Matrix([[a * c, a * c, 0, 0, 0], [a * s, a * s, 0, 0, 0], [k, -k, 0, 0, 0], [0, 0, 1, 0, 0], [0, 0, 0, 1, 0], [0, 0, 0, 0, 1]])
    vs = sp.Matrix(v)
    rim, phid = a * (v[0] + v[1]), k * (v[0] - v[1])
    Sdot_v = sp.Matrix([-rim * s * phid, rim * c * phid, 0, 0, 0, 0])
    at_v = dict(zip(qd, S * vs, strict=True))
    spin = m_w * R**2 / 2  # each wheel's spin inertia, on its own rate
    Mbar = S.T * e["M"] * S + sp.diag(spin, spin, 0, 0, 0)
    Vbar = S.T * (e["M"] * Sdot_v + e["V"].subs(at_v))
    Gbar = S.T * e["G"]
    origin = {q[0]: 0, q[1]: 0, q[2]: 0}
    J = e["Jq"] * S
    Jdot_v = (e["dJq"].subs(at_v) * S + e["Jq"] * sp.diff(S, q[2]) * phid) * vs
    # Vbar is a quadratic form in v: collected by the monomials v_j v_k, its coefficients (functions of
    # the joint angles) share their subexpressions in the CSE (1193 operations expanded, 509 collected)
    Vbar = Vbar.subs(origin).applyfunc(sp.expand)
    Vbar = Vbar.applyfunc(
        lambda e: sum((sp.factor_terms(c) * sp.Mul(*[x**n for x, n in zip(v, m, strict=True)]) for m, c in sp.Poly(e, *v).terms()),
                      sp.Integer(0))  # fmt: skip
    )
    return {
        "Mbar": Mbar.subs(origin).applyfunc(sp.expand),
        "Vbar": Vbar,
        "Gbar": Gbar.subs(origin).applyfunc(sp.expand),
        "X": e["X"],
        "J": J,
        "Jdot_v": Jdot_v.applyfunc(sp.expand),
    }


def _emit_into(name: str, args: str, outs: dict[str, sp.Matrix], doc: str) -> str:
    """A function writing the matrices ``outs`` into arrays of those names (no allocation), one CSE over all."""
    flat, where = [], []
    for out, m in outs.items():
        rows, cols = m.shape
        symmetric = rows == cols and m == m.T
        for i in range(rows):
            for j in range(cols):
                if symmetric and j < i:
                    continue
                # sin and cos of sums expanded into the angles' own: the compiled forms then take three sincos, not six
                flat.append(sp.expand_trig(m[i, j]))
                keys = [f"{i}"] if cols == 1 else [f"{i}, {j}"] + ([f"{j}, {i}"] if symmetric and i != j else [])
                where.append([f"{out}[{key}]" for key in keys])
    reps, reduced = sp.cse(flat, symbols=sp.numbered_symbols("t"), optimizations="basic")
    printer = PythonCodePrinter({"fully_qualified_modules": True, "standard": "python3"})
    used = {str(x) for e in flat for x in e.free_symbols}
    lines = [f"def {name}({args}):", f'    """{doc}"""', f"    {', '.join(PARAMS)} = p"]
    for i in range(6):
        if f"q{i}" in used:
            lines.append(f"    q{i} = q[{i}]")
    for i in range(5):
        if f"v{i}" in used:
            lines.append(f"    v{i} = v[{i}]")
    for sym, e in reps:
        lines.append(f"    {sym} = {printer.doprint(e)}")
    for targets, e in zip(where, reduced, strict=True):
        value = printer.doprint(e) if e != 0 else "0.0"
        lines.append(f"    {' = '.join(targets)} = {value}")
    return "\n".join(lines).replace("math.", "_m.") + "\n"


def generator_hash() -> str:
    """SHA-256 of this generator's source; the generated file records it."""
    return hashlib.sha256(Path(__file__).read_bytes()).hexdigest()


def generate() -> str:
    header = [
        '"""Closed-form dynamics of the paper robot. GENERATED by _generate.py; do not edit.',
        "",
        "Arguments: q (6,) = [x, y, phi, th1, th2, th3] [m, rad]; qd (6,) = qdot [m/s, rad/s];",
        "the kinetic energy and M include the wheels' mass and yaw inertia, not their spin (m_w R^2 / 2 on each wheel rate);",
        f"p = ({', '.join(PARAMS)}) in SI units; L = look-ahead distance [m].",
        '"""',
        "# flake8: noqa",
        "import math as _m",
        "",
        "import numpy as np",
        "",
        f'GENERATOR_SHA256 = "{generator_hash()}"',
        f"PARAMS = {tuple(PARAMS)!r}",
        f'SYMPY_VERSION = "{sp.__version__}"',
        "",
    ]
    parts = ["\n".join(header)]
    for variant in ("corrected", "eq19", "printed"):
        e = _model(variant)
        parts.append(_emit(f"mass_matrix_{variant}", "q, p", e["M"], f"M(q), (6, 6), {variant}.", set()))
        parts.append(_emit(f"coriolis_{variant}", "q, qd, p", e["V"], f"V(q, qdot), (6,), {variant}.", {"qd"}))
        parts.append(_emit(f"kinetic_energy_{variant}", "q, qd, p", e["T"], f"T (eq. 19) [J], {variant}.", {"qd"}))
        if variant != "eq19":
            parts.append(_emit(f"gravity_{variant}", "q, p", e["G"], f"G(q), (6,), {variant}.", set()))
            parts.append(_emit(f"com_positions_{variant}", "q, p", e["com"], f"Centres of mass of links 1-3 (eq. 16-18), (3, 3) [m], {variant}.", set()))
            parts.append(_emit(f"output_{variant}", "q, p, L", e["X"], f"X (eq. 4-5, look-ahead L), (5,) [m], {variant}.", set()))
            parts.append(_emit(f"output_jacobian_q_{variant}", "q, p, L", e["Jq"], f"dX/dq, (5, 6), {variant}.", set()))
            parts.append(_emit(f"output_jacobian_q_dot_{variant}", "q, qd, p, L", e["dJq"], f"d/dt dX/dq, (5, 6), {variant}.", {"qd"}))
    r = _reduced("corrected")
    parts.append(_emit_into("reduced_into_corrected", "q, v, p, Mbar, Vbar, Gbar", {"Mbar": r["Mbar"], "Vbar": r["Vbar"], "Gbar": r["Gbar"]},
                            "Eq. 7 at (q, v) into Mbar (5, 5), Vbar (5,), Gbar (5,), corrected (the wheels' spin in Mbar)."))
    parts.append(_emit_into("kinematics_into_corrected", "q, v, p, L, X, J, Jdot_v", {"X": r["X"], "J": r["J"], "Jdot_v": r["Jdot_v"]},
                            "X (5,), J = dX/dq S (5, 5) and Jdot v (5,) at (q, v) (eq. 4-5, look-ahead L), corrected."))
    # both at the law's state in one CSE: they share the joint angles' sincos and products of them
    parts.append(_emit_into("state_into_corrected", "q, v, p, L, X, J, Jdot_v, Mbar, Vbar, Gbar",
                            {"X": r["X"], "J": r["J"], "Jdot_v": r["Jdot_v"], "Mbar": r["Mbar"], "Vbar": r["Vbar"], "Gbar": r["Gbar"]},
                            "kinematics_into_corrected and reduced_into_corrected at once (one CSE over both), corrected."))  # fmt: skip
    parts.append(_emit("potential_energy", "q, p", _model("corrected")["U"], "U (eq. 20) [J].", set()))
    return "\n\n".join(parts)


def main() -> int:
    TARGET.write_text(generate())
    print(f"wrote {TARGET}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
