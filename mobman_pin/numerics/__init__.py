"""Numerics, written once for both engines: plain functions that numba compiles when it is installed.

* :mod:`.linalg`: small dense linear algebra: the square-root-free Cholesky, the Jacobi SVD, the damped
  least-squares inverse and its null space, an SPD solve, a symmetric pseudo-inverse.
* :mod:`.warm_sigma`: sigma_min from a warm start, certified; :mod:`.warm_dls`: the DLS from it by one SPD solve.
* :mod:`.so3`: log and exp of rotations and the orientation error, without acos near pi.
"""
