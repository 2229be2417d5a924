"""Placement: where the base stands and how the arm is posed so that a frame reaches the point the user names.

The user states the goal as an end-effector target (:class:`EEGoal`: a position, optionally an orientation, in
the world frame); :func:`place` chooses the goal configuration q = [x, y, phi, joints]:

1. **Reach** (:func:`reach_envelope`): the frame's positions over the joint ranges, sampled with the base at
   the origin, and the highest and lowest heights it reaches (refined by gradient steps from the best samples).
   A target above or below them is refused with the numbers.
2. **Seeds by inverse reachability**: a sampled arm posture whose frame stands at about the target's height,
   with a heading drawn at random, gives the base pose that puts the frame right above the target; whole-body
   damped least squares (the base's x, y, phi and the joints, within the joint ranges, held coordinates fixed)
   then solves for the target exactly.
3. **Free**: every solution is checked against the scene (coal, on the link shapes the run uses: the clearance
   at least ``clearance`` [m]) and against the robot itself (pairs of links on joints that are neither the same
   nor parent and child, and that do not already touch at the start); and the arm, the base parked at the
   solution's pose, must move there from the start posture on a straight joint path free of both (12 postures
   checked).
4. **Reachable and scored**: the best free solutions by posture are routed from the start
   (:func:`.route.plan_route`, the guided planner's own route); the cost is the route's length, plus the
   heading change from the route's last leg (parking), the joints' travel from the start posture, the distance
   to the joint limits, the inverse of the clearance and the inverse of the manipulability, each weighted
   (:class:`PlacementWeights`). The least costly wins; the generator is seeded, so the same scene gives
   the same placement.

A target that no free, routable configuration reaches raises :class:`~mobman_pin.exceptions.UnreachableError`
with the reason in numbers (too high, inside an obstacle, no free configuration, walled in); ``evidence`` is a
:class:`PlacementEvidence`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import coal
import numpy as np
import pinocchio as pin

from .._validation import as_vector
from ..dynamics.model import MobileManipulator
from ..exceptions import ScenarioError, UnreachableError
from ..geometry.footprint import base_extent
from ..geometry.obstacles import DISTANCE_REQUEST, Obstacle
from ..geometry.proximity import RobotProximity
from .route import Route, plan_route

#: the base's coordinates by name, for :attr:`EEGoal.held`
BASE_COORDINATES = ("x", "y", "phi")


@dataclass(frozen=True)
class EEGoal:
    """An end-effector target in the world frame.

    Attributes:
        position: (3,) [m], world frame (z = 0 is the axle plane; the floor is at z = -R).
        rotation: (3, 3) the frame's orientation in the world, or None (any orientation).
        frame: the frame to bring there (None: the robot's end effector).
        position_tolerance: [m]; angle_tolerance: [rad]: what counts as reached.
        held: coordinates the placement must keep, by name: ``"x"``, ``"y"`` [m], ``"phi"`` [rad] and joint names
            (SI); the others are the placement's to choose.
    """

    position: np.ndarray
    rotation: np.ndarray | None = None
    frame: str | None = None
    position_tolerance: float = 0.01
    angle_tolerance: float = math.radians(3.0)
    held: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", as_vector("ee goal position", self.position, 3))
        if self.rotation is not None:
            R = np.asarray(self.rotation, dtype=float)
            if R.shape != (3, 3) or not np.all(np.isfinite(R)) or np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0:
                raise ScenarioError(f"ee goal rotation: expected a rotation matrix (3, 3), got {self.rotation!r}")
            object.__setattr__(self, "rotation", R)
        for name, tol in (("position_tolerance", self.position_tolerance), ("angle_tolerance", self.angle_tolerance)):
            if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0):
                raise ScenarioError(f"ee goal {name}: expected a number > 0, got {tol!r}")
        object.__setattr__(self, "held", dict(self.held))


class PlacementWeights(NamedTuple):
    """How :func:`place` weighs a free, routable candidate (cost = route length [m] + the terms below)."""

    facing: float = 0.3  #: [m/rad] times the target's bearing from the base's heading (0: the target straight ahead)
    turn: float = 2.0  #: [m/rad] times the heading change from the route's last leg to the goal's heading (parking)
    travel: float = 0.5  #: [m/rad] times the joints' travel from the start posture (|q_goal - q_start| over the joints)
    limits: float = 0.5  #: times the mean squared distance to mid-range, in half ranges (0 at mid-range, 1 at a limit)
    clearance: float = 0.02  #: [m^2] over the clearance [m]
    manipulability: float = 0.02  #: over the frame's manipulability sqrt(det(J J^T)) of the position rows


class Placement(NamedTuple):
    """The chosen goal configuration and why it won."""

    q: np.ndarray  #: (nq,) the goal configuration
    cost: float
    route_length: float  #: [m] the base point's route from the start
    clearance: float  #: [m] the smallest distance of the robot to the scene at q
    manipulability: float  #: sqrt(det(J J^T)) of the frame's position rows at q
    position_error: float  #: [m] at q
    angle_error: float  #: [rad] at q (0 without an orientation)
    seeds: int  #: seeds tried
    solved: int  #: of them, IK solutions within the tolerances
    free: int  #: of those, free of the scene and of the robot itself


class PlacementEvidence(NamedTuple):
    """Why a target has no placement (:attr:`UnreachableError.evidence`)."""

    reason: str
    z_range: tuple[float, float]  #: the frame's lowest and highest world z over the joint ranges [m]
    seeds: int
    solved: int
    free: int
    best_error: float  #: [m] the smallest position error an IK run reached
    best_clearance: float  #: [m] the largest clearance of a solution (negative: every one penetrates)


class _Kinematics:
    """The frame's pose and its Jacobian in the public coordinates q = [x, y, phi, joints] (the base as holonomic)."""

    def __init__(self, robot: MobileManipulator, frame: str | None) -> None:
        model = robot.model
        name = robot.ee_frame if frame is None else frame
        if not model.existFrame(name):
            names = sorted({f.name for f in model.frames if f.name not in ("universe", "mobman_P")})
            raise ScenarioError(f"ee goal frame {name!r}: the robot has no such frame; its frames are {names}")
        self.robot, self.frame, self.fid = robot, name, model.getFrameId(name)
        self.data = model.createData()
        self.columns = np.array([0, 1, 2] + [model.joints[model.getJointId(j)].idx_v for j in robot.joint_names], dtype=int)

    def pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position (3,), rotation (3, 3), Jacobian (6, nq): linear rows, then angular, world-aligned)."""
        model, data = self.robot.model, self.data
        qm = self.robot.model_configuration(q)
        pin.computeJointJacobians(model, data, qm)
        pin.updateFramePlacements(model, data)
        M = data.oMf[self.fid]
        J = pin.getFrameJacobian(model, data, self.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return M.translation.copy(), M.rotation.copy(), J[:, self.columns]


def _clamp(robot: MobileManipulator, q: np.ndarray) -> None:
    np.clip(q[3:], robot.joint_lower, robot.joint_upper, out=q[3:])


def _solve(kin: _Kinematics, q: np.ndarray, free: np.ndarray, goal: EEGoal, iterations: int = 200) -> tuple[np.ndarray, float, float]:
    """Damped least squares from q over the coordinates ``free`` (bool (nq,)): (q, position error [m], angle [rad])."""
    q = q.copy()
    rows = slice(0, 6) if goal.rotation is not None else slice(0, 3)
    ep = ea = math.inf
    for _ in range(iterations):
        p, R, J = kin.pose(q)
        e = np.zeros(6)
        e[:3] = goal.position - p
        if goal.rotation is not None:
            e[3:] = pin.log3(goal.rotation @ R.T)
        ep, ea = float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
        if ep < 1e-6 and ea < 1e-6:
            break
        A = J[rows][:, free]
        lam2 = 1e-4 + 1e-2 * min(ep, 1.0) ** 2
        dq = A.T @ np.linalg.solve(A @ A.T + lam2 * np.eye(A.shape[0]), e[rows])
        step = float(np.linalg.norm(dq))
        if step > 0.3:
            dq *= 0.3 / step
        q[free] += dq
        _clamp(kin.robot, q)
    return q, ep, ea


def _sample_postures(robot: MobileManipulator, n: int, rng: np.random.Generator) -> np.ndarray:
    """n arm postures (n, nq - 3) uniform in the joint ranges (a continuous joint's range taken as [-pi, pi])."""
    lo, hi = np.maximum(robot.joint_lower, -math.pi), np.minimum(robot.joint_upper, math.pi)
    return rng.uniform(lo, hi, (n, robot.nq - 3))


class ReachEnvelope(NamedTuple):
    """Where the frame can be, relative to the base at the origin (heading 0)."""

    postures: np.ndarray  #: (n, nq - 3) sampled arm postures
    points: np.ndarray  #: (n, 3) the frame's position at each, world = base frame [m]
    z_min: float  #: the lowest world z the frame reaches [m] (refined)
    z_max: float  #: the highest [m] (refined)


def reach_envelope(robot: MobileManipulator, frame: str | None = None, *, samples: int = 2048, seed: int = 0) -> ReachEnvelope:
    """The frame's reach over the joint ranges (see the module doc), the base at the origin."""
    kin = _Kinematics(robot, frame)
    rng = np.random.default_rng(seed)
    postures = _sample_postures(robot, samples, rng)
    q = np.zeros(robot.nq)
    points = np.empty((samples, 3))
    for i, a in enumerate(postures):
        q[3:] = a
        points[i] = kin.pose(q)[0]
    extremes = []
    arm = np.zeros(robot.nq, dtype=bool)
    arm[3:] = True
    for sign in (1.0, -1.0):  # climb from the best samples toward a point far above (below) them
        best = float(sign * np.max(sign * points[:, 2]))
        for i in np.argsort(-sign * points[:, 2])[:4]:
            q[:3], q[3:] = 0.0, postures[i]
            target = points[i] + np.array([0.0, 0.0, sign * 5.0])
            goal = EEGoal(target)
            q_end, _, _ = _solve(kin, q, arm, goal, iterations=60)
            best = sign * max(sign * best, sign * kin.pose(q_end)[0][2])
        extremes.append(best)
    return ReachEnvelope(postures, points, float(extremes[1]), float(extremes[0]))


def _self_pairs(prox: RobotProximity, robot: MobileManipulator, q_start: np.ndarray) -> list[tuple[int, int]]:
    """Pairs of link shapes that may collide: on joints neither the same nor parent and child, apart at the start."""
    model, gm = robot.model, prox.geom_model
    objs = gm.geometryObjects
    pin.forwardKinematics(model, robot.data, robot.model_configuration(q_start))
    gd = gm.createData()
    pin.updateGeometryPlacements(model, robot.data, gm, gd)
    out = []
    for i in range(len(objs)):
        for j in range(i + 1, len(objs)):
            a, b = objs[i].parentJoint, objs[j].parentJoint
            if a == b or model.parents[a] == b or model.parents[b] == a:
                continue
            if _pair_distance(objs[i].geometry, gd.oMg[i], objs[j].geometry, gd.oMg[j]) > 0.0:
                out.append((i, j))
    return out


def _pair_distance(g1: coal.CollisionGeometry, M1: pin.SE3, g2: coal.CollisionGeometry, M2: pin.SE3) -> float:
    res = coal.DistanceResult()
    return float(coal.distance(g1, coal.Transform3s(M1.rotation, M1.translation), g2, coal.Transform3s(M2.rotation, M2.translation),
                               DISTANCE_REQUEST, res))  # fmt: skip


def _self_clear(prox: RobotProximity, robot: MobileManipulator, pairs: Sequence[tuple[int, int]], q: np.ndarray, gap: float) -> bool:
    pin.forwardKinematics(robot.model, robot.data, robot.model_configuration(q))
    gd = prox.geom_model.createData()
    pin.updateGeometryPlacements(robot.model, robot.data, prox.geom_model, gd)
    objs = prox.geom_model.geometryObjects
    return all(_pair_distance(objs[i].geometry, gd.oMg[i], objs[j].geometry, gd.oMg[j]) > gap for i, j in pairs)


def _arm_path_free(prox: RobotProximity, robot: MobileManipulator, pairs: Sequence[tuple[int, int]], q_start: np.ndarray,
                   q_goal: np.ndarray, samples: int = 12) -> bool:  # fmt: skip
    """Whether the arm moves from the start posture to q_goal's on a straight joint path free of the scene and of itself.

    The base stands at q_goal's pose; ``samples`` postures are checked (the last, q_goal's own, is checked already).
    """
    q = q_goal.copy()
    for s in np.linspace(0.0, 1.0, samples, endpoint=False):
        q[3:] = (1.0 - s) * q_start[3:] + s * q_goal[3:]
        if np.min(prox.clearances(prox.pairs(q)), initial=math.inf) <= 0.0 or not _self_clear(prox, robot, pairs, q, 0.0):
            return False
    return True


def _held_mask(robot: MobileManipulator, held: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """(free (nq,) bool, the held values written into a q (nq,), NaN elsewhere)."""
    names = [*BASE_COORDINATES, *robot.joint_names]
    free, values = np.ones(robot.nq, dtype=bool), np.full(robot.nq, np.nan)
    for name, x in held.items():
        if name not in names:
            raise ScenarioError(f"ee goal held coordinate {name!r}: expected one of {names}")
        i = names.index(name)
        free[i], values[i] = False, float(x)
    return free, values


def place(
    robot: MobileManipulator, goal: EEGoal, q_start: np.ndarray, obstacles: Sequence[Obstacle] = (), *, meshes: str = "pieces",
    clearance: float = 0.05, margin: float = 0.15, seeds: int = 512, candidates: int = 40, seed: int = 0,
    weights: PlacementWeights | None = None,
) -> Placement:  # fmt: skip
    """The goal configuration that puts ``goal.frame`` on the target (see the module doc).

    ``clearance`` [m]: the least distance to the scene a placement keeps; ``margin`` [m]: the route's (as the
    guided planner's); ``seeds``: IK runs; ``candidates``: how many of the best free solutions are routed.

    Raises:
        UnreachableError: no free configuration reached from the start puts the frame on the target; the message
            says why in numbers, ``evidence`` is a :class:`PlacementEvidence`.
        ScenarioError: an unknown frame or held coordinate.
    """
    weights = PlacementWeights() if weights is None else weights
    kin = _Kinematics(robot, goal.frame)
    free, held = _held_mask(robot, goal.held)
    env = reach_envelope(robot, goal.frame, seed=seed)
    floor = -robot.drive.R
    t = goal.position

    def refuse(reason: str, solved: int = 0, n_free: int = 0, best_error: float = math.nan, best_clear: float = math.nan) -> UnreachableError:
        evidence = PlacementEvidence(reason, (env.z_min, env.z_max), seeds, solved, n_free, best_error, best_clear)
        return UnreachableError(f"unreachable: {reason}", evidence)

    tol = goal.position_tolerance
    if t[2] < floor:
        raise refuse(f"the target is {floor - t[2]:.2f} m below the floor (z = {t[2]:g} m; the floor is at z = {floor:g} m)")
    if t[2] > env.z_max + tol:
        raise refuse(f"{kin.frame!r} reaches at most {env.z_max - floor:.2f} m above the floor; the target is at {t[2] - floor:.2f} m")
    if t[2] < env.z_min - tol:  # an arm held high (a mast), whose frame cannot come down to the floor
        raise refuse(f"{kin.frame!r} reaches at least {env.z_min - floor:.2f} m above the floor; the target is at {t[2] - floor:.2f} m")
    for o in obstacles:
        d = o.distance_to_point(t).distance
        if d <= 0.0:
            raise refuse(f"the target {np.round(t, 3).tolist()} is inside obstacle {o.name!r}")
    prox = RobotProximity(robot, obstacles, meshes=meshes)
    self_pairs = _self_pairs(prox, robot, q_start)
    rng = np.random.default_rng(seed)
    ahead = np.abs(np.arctan2(env.points[:, 1], env.points[:, 0])) < math.radians(60.0)  # the frame ahead of the base
    height_gap = np.abs(env.points[:, 2] - t[2]) + np.where(ahead, 0.0, 0.2)
    order = np.argsort(height_gap)[: max(seeds, 1) * 4]  # postures at about the target's height, the frame ahead first
    solutions: list[tuple[np.ndarray, float, float, float]] = []  # (q, position error, angle error, clearance)
    best_error, best_clear = math.inf, -math.inf
    n_solved = n_near = n_self = n_blocked = 0
    for _ in range(seeds):
        i = int(order[rng.integers(len(order))])
        phi = float(rng.uniform(-math.pi, math.pi))
        c, s = math.cos(phi), math.sin(phi)
        a, b = env.points[i, :2]
        q = np.concatenate([[t[0] - (c * a - s * b), t[1] - (s * a + c * b), phi], env.postures[i]])
        q[~free] = held[~free]
        q, ep, ea = _solve(kin, q, free, goal)
        best_error = min(best_error, ep)
        if ep > tol or (goal.rotation is not None and ea > goal.angle_tolerance):
            continue
        n_solved += 1
        clear = float(np.min(prox.clearances(prox.pairs(q)), initial=math.inf))
        best_clear = max(best_clear, clear)
        if clear < clearance:
            n_near += 1
            continue
        if not _self_clear(prox, robot, self_pairs, q, 0.005):
            n_self += 1
            continue
        if not _arm_path_free(prox, robot, self_pairs, q_start, q):
            n_blocked += 1
            continue
        solutions.append((q, ep, ea, clear))
    if n_solved == 0:
        raise refuse(f"no configuration within the joint ranges puts {kin.frame!r} on the target {np.round(t, 3).tolist()}: the nearest of "
                     f"{seeds} whole-body IK runs stopped {best_error:.3f} m from it", 0, 0, best_error)  # fmt: skip
    if not solutions:
        why = [f"{n_near} nearer the scene than {clearance:g} m (the best keeps {best_clear:.3f} m)" if n_near else "",
               f"{n_self} in collision with the robot itself" if n_self else "",
               f"{n_blocked} without a straight arm path from the start posture at the parked base" if n_blocked else ""]  # fmt: skip
        raise refuse(f"{n_solved} of {seeds} configurations put {kin.frame!r} on the target, none usable: " + ", ".join(w for w in why if w),
                     n_solved, 0, best_error, best_clear)  # fmt: skip
    mid, half = (robot.joint_lower + robot.joint_upper) / 2, (robot.joint_upper - robot.joint_lower) / 2

    def posture_cost(q: np.ndarray, clear: float) -> tuple[float, float, float]:
        J = kin.pose(q)[2][:3]
        travel = float(np.linalg.norm(q[3:] - q_start[3:]))
        manip = math.sqrt(max(float(np.linalg.det(J @ J.T)), 0.0))
        bounded = np.isfinite(half) & (half < 10.0)
        lim = float(np.mean(((q[3:][bounded] - mid[bounded]) / half[bounded]) ** 2)) if np.any(bounded) else 0.0
        clear = min(clear, 10.0)  # the seed loop's clearance (inf without obstacles), at most 10 m
        bearing = abs(math.remainder(math.atan2(t[1] - q[1], t[0] - q[0]) - q[2], 2 * math.pi))
        cost = weights.facing * bearing + weights.travel * travel + weights.limits * lim + weights.clearance / max(clear, 1e-3) + weights.manipulability / max(manip, 1e-6)
        return cost, clear, manip

    scored = sorted(((posture_cost(q, c), q, ep, ea) for q, ep, ea, c in solutions), key=lambda s: s[0][0])[:candidates]
    base = base_extent(robot)
    best: Placement | None = None
    reason = ""
    for (cost, clear, manip), q, ep, ea in scored:
        found = plan_route(q_start, q, obstacles, base, margin)
        if not isinstance(found, Route):
            reason = found.reason
            continue
        leg = found.points[-1] - found.points[-2]
        turn = abs(math.remainder(q[2] - math.atan2(leg[1], leg[0]), 2 * math.pi)) if np.hypot(*leg) > 1e-9 else 0.0
        total = found.length + weights.turn * turn + cost
        if best is None or total < best.cost:
            best = Placement(q, total, found.length, clear, manip, ep, ea, seeds, n_solved, len(solutions))
    if best is None:
        raise refuse(f"{len(solutions)} free configurations put {kin.frame!r} on the target, but no route leads the base to any of "
                     f"them: {reason}", n_solved, len(solutions), best_error, best_clear)  # fmt: skip
    return best


def ee_error(robot: MobileManipulator, goal: EEGoal, q: np.ndarray) -> tuple[float, float]:
    """(position error [m], angle error [rad]; 0 without an orientation) of ``goal.frame`` at q against the target."""
    p, R, _ = _Kinematics(robot, goal.frame).pose(np.asarray(q, dtype=float))
    angle = float(np.linalg.norm(pin.log3(goal.rotation @ R.T))) if goal.rotation is not None else 0.0
    return float(np.linalg.norm(goal.position - p)), angle


__all__ = ["BASE_COORDINATES", "EEGoal", "Placement", "PlacementEvidence", "PlacementWeights", "ReachEnvelope", "ee_error", "place",
           "reach_envelope"]  # fmt: skip
