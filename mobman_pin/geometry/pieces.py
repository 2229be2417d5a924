"""A mesh link as convex pieces, where its one convex hull stands far off the mesh.

A link's hull (:mod:`.hulls`) holds the mesh, so it is conservative, but it can
stand off the mesh by centimetres where the mesh is concave: an L-shaped
bracket, an arm's shoulder. :func:`decompose` cuts such a mesh into pieces and
measures each piece as the hull of its part of the surface:

* Every mesh triangle lies wholly in one piece's part (the triangles are first
  split at their longest edges until no edge is longer than a twelfth of the
  mesh's diagonal, and each is given to the side of a cut that holds its
  centroid). So the union of the pieces' hulls holds the whole surface, and
  the distance to the union is never larger than the distance to the mesh:
  the pieces are conservative by construction, as the one hull is.
* Cuts are planes normal to the mesh frame's axes, at nine quantiles of the
  triangles' centroids along each axis. The piece that stands off most is cut
  where the two sides' hulls hold the least volume (the approximate convex
  decomposition's criterion), up to :data:`MAX_PIECES` pieces.
* The *standoff* of a set of pieces is how far their surface stands off the
  mesh: the largest distance to the mesh's triangles over :data:`SAMPLES`
  points per piece drawn on its faces by area (a fixed seed), and the
  centroid and edge midpoints of its 50 largest faces, leaving out the
  points inside the mesh (generalized winding number above 1/2). Points of
  one piece inside another count too, which can only raise it; on the named
  robots' meshes leaving them out changed no standoff. The fewest pieces whose standoff is within
  ``tolerance`` are kept; if no count up to the cap gets there, the fewest
  that come within 2 mm of the best seen, which is the one hull when cutting
  does not help.

Axis-aligned cuts do not help every mesh: a cup open to the floor (TIAGo's
base, 0.17-0.21 m of standoff, all of it in the cavity under the base) or a
tray (Albert's lift) need cuts along their rim that these planes do not
find. ``benchmarks/bench_named.py`` measures every named robot's standoff,
hull against pieces.

A decomposition takes 0.01-0.6 s per mesh, so the pieces are kept on disk,
keyed by the mesh's bytes, the parameters and the bytes of this module and
of :mod:`.hulls` (:func:`cache_dir`), written to
a temporary file and renamed into place, so that a killed process or two
processes at once never leave half a file; a file that cannot be read is
computed again.
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import coal
import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..exceptions import DescriptionError, InputError
from .hulls import Hull, convex_hull, mesh_points

#: the most triangles a mesh is cut into pieces from: the standoff's cost grows faster than its triangles (a sphere of
#: 82 k triangles took 9 s, one of 1.3 M took 220 s and 13 GB); a larger mesh is measured as its convex hull
MAX_FACES = 50_000
#: the largest standoff left alone [m]
TOLERANCE = 0.02
#: the most pieces one mesh becomes
MAX_PIECES = 8
#: points drawn per piece to measure its standoff
SAMPLES = 200
#: the triangles are split until no edge is longer than the mesh's diagonal over this
_SUBDIVISION = 12
#: the code that makes the pieces (this module and the hull's): its bytes are part of the cache key, so a change
#: to either is never answered from a file the old code wrote
_SOURCES = (Path(__file__), Path(__file__).with_name("hulls.py"))


class Pieces(NamedTuple):
    """A mesh's convex pieces and how far they, and its one hull, stand off it."""

    hulls: tuple[Hull, ...]  #: one or more; one is the mesh's convex hull
    standoff: float  #: the pieces' standoff [m] (the module doc's measure)
    hull_standoff: float  #: the one hull's [m]


def mesh_triangles(geometry: coal.CollisionGeometry) -> tuple[np.ndarray, np.ndarray] | None:
    """A coal mesh's vertices (k, 3) [m] and triangles (t, 3) int, in its frame; None for another shape."""
    V = mesh_points(geometry)
    if V is None:
        return None
    F = np.empty((geometry.num_tris, 3), dtype=np.int64)
    for i in range(geometry.num_tris):
        t = geometry.tri_indices(i)
        F[i] = t[0], t[1], t[2]
    return V, F


# ------------------------------------------------------------------ measures
def _closest_distances(P: np.ndarray, T: np.ndarray) -> np.ndarray:
    """The distance (s,) from each point P (s, 3) to the nearest of the triangles T (t, 3, 3) [m] (Ericson's regions)."""
    A, B, C = T[:, 0], T[:, 1], T[:, 2]
    ab, ac = B - A, C - A
    out = np.empty(len(P))
    for s0 in range(0, len(P), 32):  # (32, t, 3) temporaries
        X = P[s0 : s0 + 32, None, :]
        ap, bp, cp = X - A, X - B, X - C
        d1, d2 = (ab * ap).sum(-1), (ac * ap).sum(-1)
        d3, d4 = (ab * bp).sum(-1), (ac * bp).sum(-1)
        d5, d6 = (ab * cp).sum(-1), (ac * cp).sum(-1)
        va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
        with np.errstate(divide="ignore", invalid="ignore"):
            denom = va + vb + vc
            v, w = vb / denom, vc / denom
            Q = A + ab * v[..., None] + ac * w[..., None]  # the face's interior
            t_ab, t_ac, t_bc = d1 / (d1 - d3), d2 / (d2 - d6), (d4 - d3) / ((d4 - d3) + (d5 - d6))
        Q = np.where(((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0))[..., None], B + (C - B) * t_bc[..., None], Q)
        Q = np.where(((vb <= 0) & (d2 >= 0) & (d6 <= 0))[..., None], A + ac * t_ac[..., None], Q)
        Q = np.where(((vc <= 0) & (d1 >= 0) & (d3 <= 0))[..., None], A + ab * t_ab[..., None], Q)
        Q = np.where(((d6 >= 0) & (d5 <= d6))[..., None], C, Q)
        Q = np.where(((d3 >= 0) & (d4 <= d3))[..., None], B, Q)
        Q = np.where(((d1 <= 0) & (d2 <= 0))[..., None], A, Q)
        out[s0 : s0 + 32] = np.sqrt(((X - Q) ** 2).sum(-1).min(axis=1))
    return out


def _winding(P: np.ndarray, T: np.ndarray) -> np.ndarray:
    """The generalized winding number (s,) of the triangles T (t, 3, 3) about each point P (s, 3).

    1 inside a closed outward surface, 0 outside, in between near holes (Van Oosterom and Strackee's solid angle).
    """
    out = np.empty(len(P))
    for s0 in range(0, len(P), 32):
        a, b, c = (T[None, :, k] - P[s0 : s0 + 32, None] for k in range(3))
        la, lb, lc = (np.sqrt((x * x).sum(-1)) for x in (a, b, c))
        det = (a * np.cross(b, c)).sum(-1)
        den = la * lb * lc + (a * b).sum(-1) * lc + (b * c).sum(-1) * la + (c * a).sum(-1) * lb
        out[s0 : s0 + 32] = np.arctan2(det, den).sum(axis=1) / (2.0 * np.pi)
    return out


def _surface_samples(h: Hull, n: int, rng: np.random.Generator) -> np.ndarray:
    """Points on the faces of h: n drawn by area, then the centroid and edge midpoints of its n / 4 largest faces."""
    a, b, c = (h.vertices[h.triangles[:, k]] for k in range(3))
    area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    f = rng.choice(len(area), size=n, p=area / area.sum())
    u, w = rng.random(n), rng.random(n)
    flip = u + w > 1.0
    u[flip], w[flip] = 1.0 - u[flip], 1.0 - w[flip]
    drawn = a[f] + u[:, None] * (b[f] - a[f]) + w[:, None] * (c[f] - a[f])
    big = np.argsort(-area, kind="stable")[: max(1, n // 4)]
    a, b, c = a[big], b[big], c[big]
    return np.concatenate([drawn, (a + b + c) / 3.0, 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)])


def standoff(pieces: Sequence[Hull], V: np.ndarray, F: np.ndarray, *, samples: int = SAMPLES) -> float:
    """How far the union of ``pieces`` stands off the mesh (V, F) [m]: the module doc's measure (sampled, seed 0)."""
    T = V[F]
    rng = np.random.default_rng(0)
    worst = 0.0
    for h in pieces:
        P = _surface_samples(h, samples, rng)
        P = P[np.abs(_winding(P, T)) < 0.5]
        if len(P):
            worst = max(worst, float(_closest_distances(P, T).max()))
    return worst


# ------------------------------------------------------------- the cutting
def _subdivide(T: np.ndarray, h: float) -> np.ndarray:
    """The triangles T (t, 3, 3) split at their longest edge's midpoint until no edge is longer than h [m]."""
    done = []
    while len(T):
        L = np.linalg.norm(T[:, [1, 2, 0]] - T, axis=2)  # edge k runs from vertex k to k + 1
        k = np.argmax(L, axis=1)
        long = L[np.arange(len(T)), k] > h
        done.append(T[~long])
        T, k = T[long], k[long]
        T = np.take_along_axis(T, ((k[:, None] + np.arange(3)) % 3)[:, :, None], axis=1)  # the longest edge first
        m = 0.5 * (T[:, 0] + T[:, 1])
        T = np.concatenate([np.stack([T[:, 0], m, T[:, 2]], axis=1), np.stack([m, T[:, 1], T[:, 2]], axis=1)])
    return np.concatenate(done)


def _hull_or_none(points: np.ndarray) -> Hull | None:
    try:
        return convex_hull(points)
    except DescriptionError:  # a flat part: not a piece
        return None


def _volume(points: np.ndarray) -> float:
    try:
        return float(ConvexHull(points).volume)
    except (QhullError, ValueError):
        return 0.0


def _cut(T: np.ndarray, cell: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The cell (indices into T) cut in two where the sides' hulls hold the least volume; None if it cannot be cut."""
    centroid = T[cell].mean(axis=1)
    best: tuple[float, np.ndarray, np.ndarray] | None = None
    for axis in range(3):
        p = centroid[:, axis]
        for cut in np.unique(np.quantile(p, np.linspace(0.1, 0.9, 9))):
            low, high = cell[p <= cut], cell[p > cut]
            if len(low) < 2 or len(high) < 2:
                continue
            v = _volume(T[low].reshape(-1, 3)) + _volume(T[high].reshape(-1, 3))
            if best is None or v < best[0]:
                best = (v, low, high)
    return None if best is None else (best[1], best[2])


def _decompose(V: np.ndarray, F: np.ndarray, tolerance: float, max_pieces: int, name: str) -> Pieces:
    one = convex_hull(V, name)
    if not len(F):  # vertices without faces: nothing to stand off from
        return Pieces((one,), float("nan"), float("nan"))
    e0 = standoff([one], V, F)
    if e0 <= tolerance or max_pieces == 1:
        return Pieces((one,), e0, e0)
    T = _subdivide(V[F], float(np.linalg.norm(V.max(axis=0) - V.min(axis=0))) / _SUBDIVISION)
    cells, shapes = [np.arange(len(T))], [one]  # each cell's triangles (indices into T) and its hull
    own = [e0]  # each cell's standoff, measured alone
    history: list[tuple[tuple[Hull, ...], float]] = [((one,), e0)]
    while len(cells) < max_pieces:
        i = int(np.argmax(own))
        halves = _cut(T, cells[i])
        if halves is None:
            break
        a, b = (_hull_or_none(T[c].reshape(-1, 3)) for c in halves)
        if a is None or b is None:
            break
        cells[i : i + 1], shapes[i : i + 1] = list(halves), [a, b]
        own[i : i + 1] = [standoff([a], V, F), standoff([b], V, F)]
        history.append((tuple(shapes), standoff(shapes, V, F)))
        if history[-1][1] <= tolerance:
            break
    best = min(e for _, e in history)
    target = tolerance if best <= tolerance else best + 0.002
    hs, e = next(entry for entry in history if entry[1] <= target)
    return Pieces(hs, e, e0)


# ------------------------------------------------------------- the cache
def cache_dir() -> Path:
    """Where pieces are kept: ``pieces/`` in ``$MOBMAN_PIN_CACHE``, else in ``$XDG_CACHE_HOME/mobman_pin``.

    Without either, ``~/.cache/mobman_pin``: each user has their own (made with mode 0o700).
    """
    root = os.environ.get("MOBMAN_PIN_CACHE") or os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "mobman_pin")
    return Path(root) / "pieces"


def _key(V: np.ndarray, F: np.ndarray, tolerance: float, max_pieces: int) -> str:
    digest = hashlib.sha256()
    for part in (np.ascontiguousarray(V, dtype=np.float64), np.ascontiguousarray(F, dtype=np.int64),
                 np.array([tolerance, max_pieces, SAMPLES, _SUBDIVISION], dtype=np.float64)):  # fmt: skip
        digest.update(part.tobytes())
    digest.update(_source_digest(_SOURCES))
    return digest.hexdigest()


@functools.lru_cache(maxsize=8)
def _source_digest(sources: tuple[Path, ...]) -> bytes:
    return hashlib.sha256(b"".join(source.read_bytes() for source in sources)).digest()


def _load(path: Path) -> Pieces | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            points, starts, e = z["points"], z["starts"], z["standoff"]
        hs = tuple(convex_hull(points[starts[k] : starts[k + 1]]) for k in range(len(starts) - 1))
        return Pieces(hs, float(e[0]), float(e[1])) if hs else None
    except Exception:  # noqa: BLE001 (np.load raises OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError)
        return None  # missing, half-written by another tool, or corrupt: computed again


def _save(path: Path, p: Pieces) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        starts = np.concatenate([[0], np.cumsum([len(h.vertices) for h in p.hulls])])
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, points=np.concatenate([h.vertices for h in p.hulls]), starts=starts,
                         standoff=np.array([p.standoff, p.hull_standoff]))  # fmt: skip
            os.replace(tmp, path)  # atomic: readers see the old file or the whole new one
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    except OSError:
        pass  # a cache that cannot be written only costs time


def decompose(V: np.ndarray, F: np.ndarray, *, tolerance: float = TOLERANCE, max_pieces: int = MAX_PIECES,
              cache: bool = True, name: str = "mesh") -> Pieces:  # fmt: skip
    """The mesh (V (k, 3) [m], F (t, 3) int) as at most ``max_pieces`` convex pieces (the module doc).

    Their standoff is within ``tolerance`` [m] where cuts can get there. They are kept in :func:`cache_dir` unless
    ``cache=False``.

    Raises:
        InputError: tolerance not a positive finite number, or max_pieces not an integer >= 1.
        DescriptionError: the mesh has no convex hull with a volume (flat, or fewer than four vertices); ``name`` names it.
    """
    if not (isinstance(tolerance, (int, float)) and np.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"tolerance={tolerance!r}: expected a positive number of metres")
    if isinstance(max_pieces, bool) or not isinstance(max_pieces, (int, np.integer)) or max_pieces < 1:
        raise InputError(f"max_pieces={max_pieces!r}: expected an integer >= 1")
    V = np.asarray(V, dtype=float).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    path, key = _entry(V, F, tolerance, max_pieces)
    if cache:
        got = _MEMO.get((path, key)) or _load(path)
        if got is not None:
            _remember((path, key), got)
            return got
    p = _decompose(V, F, float(tolerance), int(max_pieces), name)
    if cache:
        _save(path, p)
        _remember((path, key), p)
    return p


def is_cached(V: np.ndarray, F: np.ndarray, *, tolerance: float = TOLERANCE, max_pieces: int = MAX_PIECES) -> bool:
    """Whether :func:`decompose` of this mesh would read its pieces (from this process or :func:`cache_dir`), not cut them."""
    path, key = _entry(np.asarray(V, dtype=float).reshape(-1, 3), np.asarray(F, dtype=np.int64).reshape(-1, 3), tolerance, max_pieces)
    return (path, key) in _MEMO or path.is_file()


def _entry(V: np.ndarray, F: np.ndarray, tolerance: float, max_pieces: int) -> tuple[Path, str]:
    """The cache file and the key of a mesh's pieces (V (k, 3) float, F (t, 3) int64)."""
    key = _key(V, F, float(tolerance), int(max_pieces))
    return cache_dir() / f"{key}.npz", key


#: the pieces this process has read or made, by (file, key): a robot built again loads nothing (their arrays read-only)
_MEMO: dict[tuple[Path, str], Pieces] = {}


def _remember(entry: tuple[Path, str], p: Pieces) -> None:
    if len(_MEMO) >= 4096:
        _MEMO.clear()
    for h in p.hulls:  # shared from now on: read-only
        for a in (h.vertices, h.triangles, *h.neighbours):
            a.flags.writeable = False
    _MEMO[entry] = p


__all__ = ["MAX_PIECES", "SAMPLES", "TOLERANCE", "Pieces", "cache_dir", "decompose", "mesh_triangles", "standoff"]
