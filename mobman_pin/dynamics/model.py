"""The mobile manipulator on Pinocchio: the URDF with its spinning wheels, projected through S(q).

:class:`MobileManipulator` builds from any differential-drive URDF one
Pinocchio model whose root is a composite PX-PY-RZ joint at the axle midpoint
P, heading along the driving direction, with the **wheel joints kept as
bodies**: their mass moves with the base and their spin inertia enters the
reduced dynamics. Passive joints (casters, suspensions, mimic joints, joints
without an actuator) are locked.

Coordinates (the public ones):

* ``q = [x, y, phi, joints...]`` (nq): (x, y) is P in the world, phi the
  heading of the driving direction, then one coordinate per active joint, in
  the order of :attr:`MobileManipulator.joint_names`. The wheel angles are not
  state: an axisymmetric wheel's dynamics do not depend on them.
* ``v = [w_r, w_l, joint rates...]`` (nv = nq - 1): the wheel rates are the
  URDF wheel joints' own velocities (their axis and sign) [rad/s].
* ``tau = [tau_r, tau_l, joint efforts...]`` (nv): wheel torques act on the
  wheel joints, so commands map to the robot's motors [N m, N].

The world z = 0 is the axle plane (P's height); the floor is at z = -R.

Pinocchio's own model has more coordinates (the wheel angles, and cos/sin
pairs for continuous joints): :meth:`~MobileManipulator.model_configuration`
and :meth:`~MobileManipulator.velocity_map` translate. Everything is computed
by Pinocchio (CRBA, RNEA, frame Jacobians); for the paper robot, the closed
forms in :mod:`mobman_pin.closed_form` are an independent check.

Not thread-safe: each instance owns one ``pinocchio.Data``.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from .._validation import as_rows, as_vector, is_number
from ..exceptions import DescriptionError, DescriptionWarning, InputError, ParameterError
from . import description, kernels
from . import urdf as urdf_tools
from .nonholonomic import DifferentialDrive, ReducedDynamics, TaskSpaceDynamics
from .params import PaperParams

WHEEL_JOINTS = ("right_wheel_joint", "left_wheel_joint")
LOOK_AHEAD_FRAME = "look_ahead"
P_LINK = "mobman_P"
#: J below this smallest singular value (wheel columns as rim speed) makes eq. 8 ill-posed
SINGULAR_THRESHOLD = 1e-9
#: wheels whose radii differ by more than this fraction are warned about (each is modelled with its own radius)
WHEEL_RADIUS_SPREAD = 0.01


def _root_joint() -> pin.JointModelComposite:
    root = pin.JointModelComposite(3)
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelPY())
    root.addJoint(pin.JointModelRZ())
    return root


def _skew(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def _set_joint(model: pin.Model, q: np.ndarray, joint_id: int, value: float) -> None:
    j = model.joints[joint_id]
    if j.nq == 2:  # continuous: (cos, sin)
        q[j.idx_q], q[j.idx_q + 1] = math.cos(value), math.sin(value)
    elif j.nq == 1:
        q[j.idx_q] = value
    else:
        raise DescriptionError(f"joint {model.names[joint_id]!r} has {j.nq} coordinates; only 1-DoF joints are supported")


class MobileManipulator:
    """A differential-drive mobile manipulator: Pinocchio dynamics projected through S(q).

    Build it with :meth:`from_params` (the paper robot), :meth:`from_urdf`, or
    :func:`mobman_pin.dynamics.robots.load` (named robots).

    Args:
        urdf_path: the URDF file.
        wheel_joints: the (right, left) wheel joints, continuous or revolute.
        ee_frame: the end-effector frame (a link or a frame of the URDF).
        look_ahead: the base output point's distance ahead of P [m]; default:
            the larger of the base's centre of mass ahead of P and D / 2 (so it
            is always ahead of the axle).
        wheel_radius: [m], both wheels'; default: each wheel's own, from its cylinder, else its mesh bounds
            (unequal radii are modelled: ``drive.radii``; a warning above 1 % apart).
        half_track: D [m]; default: half the distance between the wheel joints.
        locked_joints: joint name to the value it is locked at [rad or m].
            Merged with the default: every passive joint (a continuous joint
            that is not a wheel, a mimic joint, a joint with effort limit 0, and
            every movable joint between the root and a wheel) locked at 0
            clipped into its range. Map a name to None to keep it free.
        package_dirs: folders holding the ``package://`` packages (a path or a
            list); the URDF's folder and its parents, ``ROS_PACKAGE_PATH`` and
            the robot packages' folders are searched too.
        gravity: [m/s^2], along -z.
        strict: raise (rather than warn) on links with unphysical inertia.
        wheel_effort: the wheels' effort limit [N m], over the URDF's; needed where the URDF
            has none (Stretch): without it their torque is unbounded, with a
            :class:`~mobman_pin.exceptions.DescriptionWarning`.
        params: the :class:`PaperParams`, for the paper robot.
        name: a label for the repr.

    Attributes:
        model, data: the Pinocchio model (root at P, wheels as bodies, passive
            joints locked) and its data.
        drive: the :class:`DifferentialDrive` (R, D, n_arm, wheel signs).
        joint_names: names of q[3:] (and of v[2:], tau[2:]).
        locked_joints: the locked joints and their values.
        joint_lower, joint_upper: position limits of q[3:] (+-inf if none).
        effort_limit: effort limits of tau, (nv,) (inf where the URDF has none).
        velocity_limit: speed limits of the joints, (nv - 2,) (inf where none) [rad/s or m/s].
        joint_types: the URDF type of each joint (revolute, continuous, prismatic).
        wheel_spin_inertia: each wheel's moment of inertia about its axis [kg m^2].
        look_ahead: distance of the base output point ahead of P [m].
        urdf_path: the URDF file the model was built from.
    """

    def __init__(
        self,
        urdf_path: str | os.PathLike[str],
        *,
        wheel_joints: Sequence[str] = WHEEL_JOINTS,
        ee_frame: str = "A",
        look_ahead: float | None = None,
        wheel_radius: float | None = None,
        half_track: float | None = None,
        locked_joints: Mapping[str, float | None] | None = None,
        package_dirs: str | os.PathLike[str] | Sequence[str | os.PathLike[str]] | None = None,
        gravity: float = 9.81,
        strict: bool = False,
        wheel_effort: float | None = None,
        params: PaperParams | None = None,
        name: str | None = None,
    ) -> None:
        if not (is_number(gravity) and math.isfinite(gravity)):
            raise ParameterError(f"gravity={gravity!r}: expected a finite number [m/s^2] (its magnitude, along -z)")
        self.urdf_path = Path(urdf_path)
        self.params = params
        self.name = name or self.urdf_path.stem
        description.validate_urdf(self.urdf_path)
        root = ElementTree.parse(self.urdf_path).getroot()
        urdf_tools.resolve_meshes(root, self.urdf_path, package_dirs)
        urdf_tools.report_inertia(urdf_tools.inertia_problems(root), self.urdf_path, strict)
        info = urdf_tools.joints(root)
        wheel_joints = tuple(wheel_joints)
        self.wheel_joints = wheel_joints
        self._check_wheel_joints(info, wheel_joints)
        link_names = {link.get("name") for link in root.findall("link")}
        ee_link = ee_frame if ee_frame in link_names else (info[ee_frame].child if ee_frame in info else None)
        locked, reasons = self._locked(info, wheel_joints, locked_joints, ee_link)
        self.locked_joints: dict[str, float] = locked
        #: why each locked joint is locked (``urdf.SUSPENSION``, ``CASTER``, ``HAND``... or ``GIVEN``: locked_joints=)
        self.lock_reasons: dict[str, str] = reasons

        # --- where P is and which way the base drives, from the fixed-base model
        xml = ElementTree.tostring(root, encoding="unicode")
        try:
            fixed = pin.buildModelFromXML(xml)
        except Exception as exc:
            raise DescriptionError(f"Pinocchio cannot load URDF file {self.urdf_path}: {exc}") from exc
        q0 = pin.neutral(fixed)
        for n, value in locked.items():
            _set_joint(fixed, q0, fixed.getJointId(n), value)
        fdata = fixed.createData()
        pin.forwardKinematics(fixed, fdata, q0)
        axes_local = [self._axis(root, n) for n in wheel_joints]
        centres = [fdata.oMi[fixed.getJointId(n)].translation.copy() for n in wheel_joints]
        axes = [fdata.oMi[fixed.getJointId(n)].rotation @ a for n, a in zip(wheel_joints, axes_local, strict=True)]
        T_P, D_urdf, signs = self._base_frame(centres, axes)

        # --- the dynamic model: a link at P, the root joint on it, passive joints locked
        urdf_root = urdf_tools.root_link(root)
        if any(link.get("name") == P_LINK for link in root.findall("link")):
            raise DescriptionError(f"URDF file {self.urdf_path} already has a link named {P_LINK!r}, a name mobman_pin reserves")
        ElementTree.SubElement(root, "link", name=P_LINK)
        p_joint = ElementTree.SubElement(root, "joint", name=f"{P_LINK}_joint", type="fixed")
        ElementTree.SubElement(p_joint, "parent", link=P_LINK)
        ElementTree.SubElement(p_joint, "child", link=urdf_root)
        inv = np.linalg.inv(T_P)
        ElementTree.SubElement(
            p_joint, "origin", xyz=" ".join(repr(float(x)) for x in inv[:3, 3]),
            rpy=f"0 0 {math.atan2(inv[1, 0], inv[0, 0])!r}",
        )  # fmt: skip
        #: the URDF as built: meshes as absolute paths, the link at P added
        self.urdf_xml = ElementTree.tostring(root, encoding="unicode")
        try:
            full = pin.buildModelFromXML(self.urdf_xml, _root_joint(), "root_joint")
            geoms = [pin.buildGeomFromUrdfString(full, self.urdf_xml, kind) for kind in (pin.GeometryType.COLLISION, pin.GeometryType.VISUAL)]
        except Exception as exc:
            raise DescriptionError(f"Pinocchio cannot load URDF file {self.urdf_path}: {exc}") from exc
        q_lock = pin.neutral(full)
        for n, value in locked.items():
            _set_joint(full, q_lock, full.getJointId(n), value)
        lock_ids = [full.getJointId(n) for n in locked]
        model, (self.collision_model, self.visual_model) = pin.buildReducedModel(full, geoms, lock_ids, q_lock)
        model.gravity = pin.Motion(np.array([0.0, 0.0, -float(gravity), 0.0, 0.0, 0.0]))

        # --- wheels: radius, inertia, signs
        wheel_ids = [model.getJointId(n) for n in wheel_joints]
        links = {link.get("name"): link for link in root.findall("link")}
        radii = []
        for n, jid, a in zip(wheel_joints, wheel_ids, axes_local, strict=True):
            child = info[n].child
            inertia = model.inertias[jid]
            urdf_tools.check_wheel_inertia(child, float(inertia.mass), np.array(inertia.lever), np.array(inertia.inertia), a)
            radii.append(urdf_tools.wheel_radius_from_geometry(links[child], a))
        if wheel_radius is None:
            if any(r is None for r in radii):
                raise DescriptionError(
                    f"cannot read the wheel radius from {self.urdf_path}: the wheel links {[info[n].child for n in wheel_joints]} "
                    "have no cylinder and no mesh; pass wheel_radius="
                )
            r_right, r_left = float(radii[0]), float(radii[1])  # type: ignore[arg-type]
            spread = abs(r_right - r_left) / max(r_right, r_left)
            if spread > WHEEL_RADIUS_SPREAD:  # modelled as they are (S's wheel columns each with its own radius)
                warnings.warn(
                    f"{self.urdf_path}: the two wheels have different radii, {r_right:.6g} m (right) and {r_left:.6g} m (left), "
                    f"{100 * spread:.2g} % apart: each is modelled with its own (pass wheel_radius= to give both one radius)",
                    DescriptionWarning, stacklevel=3,
                )  # fmt: skip
            wheel_radii = (r_right, r_left)
        else:
            if not (is_number(wheel_radius) and math.isfinite(wheel_radius) and wheel_radius > 0):
                raise ParameterError(f"wheel_radius={wheel_radius!r}: expected a finite number > 0 [m]")
            wheel_radii = (float(wheel_radius), float(wheel_radius))
        self.wheel_spin_inertia = tuple(float(a @ np.array(model.inertias[j].inertia) @ a / (a @ a)) for j, a in zip(wheel_ids, axes_local, strict=True))

        # --- index maps between the public (q, v) and Pinocchio's (q_model, v_model)
        active = [i for i in range(2, model.njoints) if model.names[i] not in wheel_joints]
        self.joint_names = tuple(model.names[i] for i in active)
        self._active_ids = active
        self._wheel_v = np.array([model.joints[j].idx_v for j in wheel_ids])
        self._arm_v = np.array([model.joints[j].idx_v for j in active], dtype=int)
        self._q_in_v = np.concatenate([[0, 1, 2], self._arm_v]).astype(int)  # q-space coordinates in v_model
        self._q_template = pin.neutral(model)
        self._lin_q = np.array([model.joints[j].idx_q for j in active if model.joints[j].nq == 1], dtype=int)
        self._lin_pub = np.array([3 + k for k, j in enumerate(active) if model.joints[j].nq == 1], dtype=int)
        self._cont_q = np.array([model.joints[j].idx_q for j in active if model.joints[j].nq == 2], dtype=int)
        self._cont_pub = np.array([3 + k for k, j in enumerate(active) if model.joints[j].nq == 2], dtype=int)
        self.joint_lower = np.array([info[n].lower for n in self.joint_names])
        self.joint_upper = np.array([info[n].upper for n in self.joint_names])
        self.effort_limit = np.array([info[n].effort for n in (*wheel_joints, *self.joint_names)])
        if wheel_effort is not None:
            if not (is_number(wheel_effort) and math.isfinite(wheel_effort) and wheel_effort > 0):
                raise ParameterError(f"wheel_effort={wheel_effort!r}: expected a finite number > 0 [N m]")
            self.effort_limit[:2] = float(wheel_effort)
        elif not np.all(np.isfinite(self.effort_limit[:2])):
            warnings.warn(
                f"{self.urdf_path}: the wheel joints {list(wheel_joints)} have no effort limit, so their torque is unbounded; "
                "give one with wheel_effort= [N m] (a scenario's robot.wheel_effort)",
                DescriptionWarning, stacklevel=3,
            )  # fmt: skip
        self.velocity_limit = np.array([info[n].velocity for n in self.joint_names])
        self.joint_types = tuple(info[n].type for n in self.joint_names)

        R = 0.5 * (wheel_radii[0] + wheel_radii[1])  # the axle's height above the floor (the base is kept level)
        D = D_urdf if half_track is None else half_track
        self.drive = DifferentialDrive(R, D, len(active), signs, wheel_radii)
        # the index maps and drive constants of the compiled forward dynamics (mobman_pin.dynamics.kernels)
        self._layout = kernels.layout(model.nv, self._wheel_v, self._arm_v, self._lin_q, self._lin_pub, self._cont_q, self._cont_pub)
        self._drive_consts = np.array([R, D, *self.drive.factors])  # each wheel's sign times its radius / R
        self._identity = np.eye(self.nv)
        self._column_scale = np.ones(self.nv)
        self._column_scale[:2] = R  # the wheel columns of J as rim speed (the singularity check of eq. 8)
        self._identity.flags.writeable = False  # Bbar of every ReducedDynamics: shared, so read-only
        self.model = model
        self.data = model.createData()

        if look_ahead is None:
            look_ahead = max(float(model.inertias[1].lever[0]), 0.5 * self.drive.D)
        if not is_number(look_ahead):
            raise InputError(f"look_ahead must be a number [m] (the base point's distance ahead of P), got {look_ahead!r}")
        look_ahead = float(look_ahead)
        if not np.isfinite(look_ahead) or look_ahead == 0.0:
            raise ParameterError(
                f"look_ahead={look_ahead!r} is invalid: the base output point must lie off the axle "
                "(a non-zero finite distance ahead of P). At P itself the velocity is always along the "
                "heading, the x and y rows of J are proportional and rank J <= 4 (errata E8)"
            )
        self.look_ahead = look_ahead
        model.addFrame(
            pin.Frame(LOOK_AHEAD_FRAME, 1, model.getFrameId(P_LINK), pin.SE3(np.eye(3), np.array([look_ahead, 0.0, 0.0])), pin.FrameType.OP_FRAME)
        )
        self.data = model.createData()
        if not model.existFrame(ee_frame):
            raise DescriptionError(
                f"URDF file {self.urdf_path} has no frame {ee_frame!r} for the end effector; "
                f"its links are {[f.name for f in model.frames if f.type == pin.FrameType.BODY and f.name != P_LINK]}"  # P: the package's own
            )
        self.ee_frame = ee_frame
        self.ee_frame_id = model.getFrameId(ee_frame)
        self._check_ee_frame(wheel_ids, active)
        self.look_ahead_frame_id = model.getFrameId(LOOK_AHEAD_FRAME)
        self._check_mass_matrix()

    def _check_ee_frame(self, wheel_ids: list[int], active: list[int]) -> None:
        """Refuse an end-effector frame that does not move with the arm: on a wheel, or fixed to the base of a robot with an arm."""
        supports = set(self.model.supports[self.model.frames[self.ee_frame_id].parentJoint])
        wheel = [self.model.names[j] for j in wheel_ids if j in supports]
        if wheel:
            raise DescriptionError(f"end-effector frame {self.ee_frame!r} turns with the wheel joint {wheel[0]!r}: "
                                   "expected a frame that moves with the arm (ee_frame=, --ee-frame)")  # fmt: skip
        if active and not supports.intersection(active):
            raise DescriptionError(
                f"end-effector frame {self.ee_frame!r} is fixed to the base: none of the arm's joints {list(self.joint_names)} "
                "moves it; expected a frame that moves with the arm (ee_frame=, --ee-frame)"
            )

    def _check_mass_matrix(self) -> None:
        """Refuse a body with a negative moment of inertia, or a joint that moves no mass, naming it.

        Either makes the reduced mass matrix lose its positive definiteness, and every step fail.
        A body is a joint's link with every link fixed (or locked) to it.
        """
        model = self.model
        for j in range(1, model.njoints):
            I = np.array(model.inertias[j].inertia)
            e = np.linalg.eigvalsh(I)
            if e[0] < -1e-9 * max(abs(e[-1]), 1e-300):
                links = [f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == j]
                owner = "the base" if j == 1 else f"joint {model.names[j]!r}"
                raise DescriptionError(
                    f"{self.urdf_path}: the body moved by {owner} (links {links}) has a negative principal moment of "
                    f"inertia, {e[0]:.3g} kg m^2 about its centre of mass: the mass matrix is not positive definite; "
                    "fix those links' <inertia>"
                )
        q = np.zeros(self.nq)
        M = pin.crba(self.model, self.data, self.model_configuration(q))
        M = np.triu(M) + np.triu(M, 1).T
        E = self.velocity_map(q)
        Mr = E.T @ M @ E
        scale = max(float(np.max(np.abs(np.diag(Mr)))), 1e-300)
        names = ("right wheel", "left wheel", *self.joint_names)
        for k, name in enumerate(names):
            if Mr[k, k] <= 1e-12 * scale:
                raise DescriptionError(
                    f"{self.urdf_path}: joint {name!r} moves no mass or inertia (its column of the reduced mass matrix "
                    "is zero): give the links it carries an <inertial>, or lock it (locked_joints=)"
                )
        smallest = float(np.linalg.eigvalsh(Mr)[0])
        if smallest <= 1e-12 * scale:
            raise DescriptionError(
                f"{self.urdf_path}: the reduced mass matrix is singular at the neutral configuration (smallest eigenvalue "
                f"{smallest:.3g}): some motion of the joints moves no mass"
            )

    # ------------------------------------------------------------------ construction helpers
    def _check_wheel_joints(self, info: Mapping[str, urdf_tools.JointInfo], wheel_joints: tuple[str, ...]) -> None:
        if len(wheel_joints) != 2 or len(set(wheel_joints)) != 2:
            raise DescriptionError(f"wheel_joints must name the right and the left wheel joint, got {list(wheel_joints)}")
        for n in wheel_joints:
            if n not in info:
                movable = [j.name for j in info.values() if j.type != "fixed"]
                raise DescriptionError(
                    f"URDF file {self.urdf_path} has no joint {n!r}; its movable joints are {movable}: name the wheels with "
                    "wheel_joints=(RIGHT, LEFT) (--wheel-joints RIGHT LEFT)"
                )
            if info[n].type not in ("continuous", "revolute"):
                raise DescriptionError(f"wheel joint {n!r} of {self.urdf_path} is {info[n].type}; expected continuous or revolute")

    def _locked(
        self, info: Mapping[str, urdf_tools.JointInfo], wheels: tuple[str, ...], given: Mapping[str, float | None] | None,
        ee_link: str | None,
    ) -> tuple[dict[str, float], dict[str, str]]:  # fmt: skip
        reasons = urdf_tools.passive_joints(info, wheels, ee_link)
        locked = {n: urdf_tools.default_lock_value(info[n]) for n in reasons}
        must = {n for w in wheels for n in urdf_tools.path_to(info, info[w].child) if n not in wheels and info[n].type != "fixed"}
        for n, value in (given or {}).items():
            if n not in info or info[n].type == "fixed":
                field = "free_joints" if value is None else "locked_joints"  # None: freed (free_joints=, --free)
                raise DescriptionError(f"{field} names {n!r}, which is not a movable joint of {self.urdf_path}")
            if n in wheels:
                raise DescriptionError(f"locked_joints names the wheel joint {n!r}; the wheels cannot be locked")
            if value is None:
                if n in must:
                    raise DescriptionError(f"joint {n!r} lies between the root and a wheel and must stay locked")
                locked.pop(n, None)
                reasons.pop(n, None)
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not math.isfinite(value):
                raise DescriptionError(f"locked_joints[{n!r}] must be a finite number (or None), got {value!r}")
            lo, hi = info[n].lower, info[n].upper
            if info[n].type in ("revolute", "prismatic") and not (lo - 1e-9 <= value <= hi + 1e-9):
                raise DescriptionError(f"locked_joints[{n!r}] = {float(value):g} is outside the joint's range [{lo:.6g}, {hi:.6g}] "
                                       f"({'rad' if info[n].type == 'revolute' else 'm'}, from {self.urdf_path.name})")  # fmt: skip
            locked[n] = float(value)
            reasons[n] = urdf_tools.GIVEN
        order = [n for n in info if n in locked]  # file order
        return {n: locked[n] for n in order}, {n: reasons[n] for n in order}

    @staticmethod
    def _axis(root: ElementTree.Element, joint: str) -> np.ndarray:
        # not an XPath built from the name: a legal name may hold a quote
        el = next((j.find("axis") for j in root.findall("joint") if j.get("name") == joint), None)
        a = np.array([float(x) for x in (el.get("xyz", "1 0 0") if el is not None else "1 0 0").split()])
        if not np.linalg.norm(a) > 0:
            raise DescriptionError(f"wheel joint {joint!r} has a zero axis")
        return a / np.linalg.norm(a)

    def _base_frame(self, centres: list[np.ndarray], axes: list[np.ndarray]) -> tuple[np.ndarray, float, tuple[float, float]]:
        """P, the heading and the wheel signs from the wheel centres and axes (root link frame)."""
        names, tol = self.wheel_joints, urdf_tools.AXIS_TOLERANCE
        a_r, a_l = axes
        angle = math.asin(min(1.0, float(np.linalg.norm(np.cross(a_r, a_l)))))
        if angle > tol:
            raise DescriptionError(
                f"the wheel axes of {names} are not parallel: {math.degrees(angle):.3g} deg apart "
                f"(at most {math.degrees(tol):.3g} deg)"
            )
        axle = a_r if a_r @ (centres[1] - centres[0]) >= 0 else -a_r
        tilt = abs(math.asin(max(-1.0, min(1.0, float(axle[2])))))
        if tilt > tol:
            raise DescriptionError(f"the wheel axes of {names} are tilted {math.degrees(tilt):.3g} deg from the floor (at most {math.degrees(tol):.3g} deg)")
        sep = centres[1] - centres[0]
        along = float(sep @ axle)
        offset = float(np.linalg.norm(sep - along * axle))
        if along <= 0.0 or offset > urdf_tools.WHEEL_OFFSET_TOLERANCE:
            raise DescriptionError(
                f"the wheels {names} do not share an axle: the left wheel is {offset:.3g} m off the right wheel's axis "
                f"(at most {urdf_tools.WHEEL_OFFSET_TOLERANCE:g} m) and {along:.3g} m along it (expected > 0: right, then left)"
            )
        y = np.array([axle[0], axle[1], 0.0])
        y /= np.linalg.norm(y)
        z = np.array([0.0, 0.0, 1.0])
        if np.cross(y, z)[0] < -0.5:  # the heading they give is the root link's -x (REP 103: x is forward)
            raise DescriptionError(
                f"wheel_joints={list(names)} are swapped: {names[0]!r} is on the left of the root link and {names[1]!r} "
                f"on its right, so the robot would be built facing backwards; pass wheel_joints={[names[1], names[0]]} "
                "(the right wheel first)"
            )
        T = np.eye(4)
        T[:3, :3] = np.column_stack([np.cross(y, z), y, z])
        T[:3, 3] = 0.5 * (centres[0] + centres[1])
        signs = (1.0 if a_r @ y > 0 else -1.0, 1.0 if a_l @ y > 0 else -1.0)
        return T, 0.5 * along, signs

    # ------------------------------------------------------------------ builders
    @classmethod
    def from_params(cls, params: PaperParams | None = None, look_ahead: float | None = None) -> MobileManipulator:
        """The paper robot: render the packaged xacro with ``params`` and build the model.

        Args:
            params: physical parameters (the defaults of :class:`PaperParams` if None).
            look_ahead: base output point ahead of P [m]; defaults to ``params.d``.
        """
        params = PaperParams() if params is None else params
        if not isinstance(params, PaperParams):
            raise ParameterError(f"params must be a PaperParams, got {type(params).__name__}")
        path = description.rendered_urdf(params)
        return cls(path, look_ahead=params.d if look_ahead is None else look_ahead, gravity=params.g, params=params, name="paper")

    @classmethod
    def from_urdf(cls, path: str | os.PathLike[str], *, xacro_args: Mapping[str, object] | None = None, **kwargs: object) -> MobileManipulator:
        """Any differential-drive URDF, or a ``.xacro`` file (see the class for the keyword arguments).

        A xacro is expanded without ROS (:func:`mobman_pin.dynamics.description.expand_xacro`) with
        ``xacro_args`` for its ``<xacro:arg>``s and ``package_dirs`` for its ``$(find pkg)``; the robot
        is named after it.
        """
        if not isinstance(path, str | os.PathLike):
            raise InputError(f"path must be the path of a URDF file (str or os.PathLike), got {type(path).__name__} {path!r}")
        path = Path(path)
        if not path.is_file():
            raise DescriptionError(f"{'xacro' if path.name.lower().endswith('.xacro') else 'URDF'} file not found: {path}")
        if path.name.lower().endswith(".xacro"):
            dirs = kwargs.get("package_dirs") or ()
            dirs = [dirs] if isinstance(dirs, str | os.PathLike) else list(dirs)  # type: ignore[call-overload]
            kwargs.setdefault("name", path.name[: -len(".xacro")].removesuffix(".urdf"))
            path = description.expand_xacro(path, xacro_args, dirs)
        elif xacro_args:
            raise InputError(f"xacro_args= is for a .xacro file; {path} is a URDF")
        return cls(path, **kwargs)  # type: ignore[arg-type]

    def __repr__(self) -> str:
        return (
            f"MobileManipulator({self.name!r}, nq={self.nq}, nv={self.nv}, R={self.drive.R:.4g} m, D={self.drive.D:.4g} m, "
            f"look_ahead={self.look_ahead:.4g} m ahead of P, ee_frame={self.ee_frame!r}, locked={self.locked_by_reason()})"
        )

    def locked_by_reason(self) -> dict[str, list[str]]:
        """Every locked joint, grouped by why it is locked (see :attr:`lock_reasons`)."""
        out: dict[str, list[str]] = {}
        for name, reason in self.lock_reasons.items():
            out.setdefault(reason, []).append(name)
        return out

    # ------------------------------------------------------------------ sizes
    @property
    def nq(self) -> int:
        """Length of q and qdot (3 + n_arm; 6 for the paper robot)."""
        return self.drive.nq

    @property
    def nv(self) -> int:
        """Length of v and tau (2 + n_arm; 5 for the paper robot)."""
        return self.drive.nv

    def _q(self, q: object) -> np.ndarray:
        return as_vector("q", q, self.nq)

    def _qv(self, q: object, v: object) -> tuple[np.ndarray, np.ndarray]:
        return self._q(q), as_vector("v", v, self.nv)

    # ------------------------------------------------------------------ unchecked layer
    # The methods below take float arrays of the right shapes and check nothing:
    # they are the hot path of controllers and simulators. Callers validate once.
    def model_configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration (model.nq) of the public q, wheel angles 0. Unchecked."""
        qm = self._q_template.copy()
        qm[:3] = q[:3]
        qm[self._lin_q] = q[self._lin_pub]
        if len(self._cont_q):
            qm[self._cont_q] = np.cos(q[self._cont_pub])
            qm[self._cont_q + 1] = np.sin(q[self._cont_pub])
        return qm

    def velocity_map(self, q: np.ndarray) -> np.ndarray:
        """E(q), (model.nv, nv): Pinocchio's velocity is E v (S(q) with the wheel rates added). Unchecked."""
        E = np.zeros((self.model.nv, self.nv))
        E[:3] = self.drive.S(q)[:3]
        E[self._wheel_v, (0, 1)] = 1.0
        E[self._arm_v, np.arange(2, self.nv)] = 1.0
        return E

    def velocity_map_dot(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """dE/dt along (q, v), (model.nv, nv); only the x and y rows vary. Unchecked."""
        Ed = np.zeros((self.model.nv, self.nv))
        Ed[:3] = self.drive.S_dot(q, v)[:3]
        return Ed

    def reduced_dynamics_unchecked(self, q: np.ndarray, v: np.ndarray) -> ReducedDynamics:
        """Eq. 7 at (q, v) without input checks: Mbar = E^T M E, Vbar = E^T (C E v + M Edot v), Gbar = E^T G.

        Vbar is one RNEA call with acceleration Edot v, minus gravity. Bbar is
        the identity: the torques act on the wheel and arm joints, which E maps
        one to one.
        """
        model, data = self.model, self.data
        qm = self.model_configuration(q)
        E = self.velocity_map(q)
        vm = E @ v
        M = pin.crba(model, data, qm)
        M = np.triu(M) + np.triu(M, 1).T
        G = pin.computeGeneralizedGravity(model, data, qm).copy()
        a = self.velocity_map_dot(q, v) @ v
        V_plus = pin.rnea(model, data, qm, vm, a) - G
        Et = E.T
        return ReducedDynamics(Et @ M @ E, Et @ V_plus, Et @ G, np.eye(self.nv))

    def forward_dynamics_unchecked(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """v' of eq. 7 without input checks: the Cholesky solve of Mbar v' = tau - Vbar - Gbar (reduced_dynamics_unchecked).

        The reference engine's step uses this form, not the compiled kernel (see docs/design.md, traps).
        """
        rd = self.reduced_dynamics_unchecked(q, v)
        return _spd_solve(rd.Mbar, tau - rd.Vbar - rd.Gbar)

    def output_kinematics_unchecked(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """X, J and Jdot at (q, v) without input checks.

        Leaves ``data`` with the joint placements and the joint Jacobians of q
        (what the whole-body repulsion needs).
        """
        qm, vm, _ = kernels.model_inputs(q, v, self._q_template, self._layout, self._drive_consts)
        model, data = self.model, self.data
        pin.computeJointJacobiansTimeVariation(model, data, qm, vm)
        pin.updateFramePlacements(model, data)
        world = pin.ReferenceFrame.WORLD
        a, b = self.ee_frame_id, self.look_ahead_frame_id
        pa, pb = data.oMf[a].translation, data.oMf[b].translation
        J, Jdot = kernels.output_terms(
            pin.getFrameJacobian(model, data, a, world), pin.getFrameJacobianTimeVariation(model, data, a, world), pa,
            pin.getFrameJacobian(model, data, b, world), pin.getFrameJacobianTimeVariation(model, data, b, world), pb,
            vm, q[2], self._layout, self._drive_consts,
        )  # fmt: skip
        return np.concatenate([pa, pb[:2]]), J, Jdot

    def energy_unchecked(self, q: np.ndarray, v: np.ndarray) -> float:
        """T + U [J] at (q, v) without input checks (wheel spin included)."""
        qm = self.model_configuration(q)
        vm = self.velocity_map(q) @ v
        return float(pin.computeKineticEnergy(self.model, self.data, qm, vm) + pin.computePotentialEnergy(self.model, self.data, qm))

    def joint_jacobian_unchecked(self, joint_id: int, point: np.ndarray, E: np.ndarray) -> np.ndarray:
        """(3, nv): the velocity of the world point ``point`` moving with ``joint_id`` is this times v.

        Uses the joint Jacobians of the last kinematics call on ``data`` and E = velocity_map(q).
        """
        Jw = pin.getJointJacobian(self.model, self.data, joint_id, pin.ReferenceFrame.WORLD)
        return (Jw[:3] - _skew(point) @ Jw[3:]) @ E

    # ------------------------------------------------------------------ q-space terms
    def mass_matrix(self, q: object) -> np.ndarray:
        """M(q) over q, (nq, nq), full and symmetric [kg, kg m, kg m^2] (eq. 6).

        The wheels' mass and yaw inertia are in it; their spin inertia is not
        (it acts on the wheel rates: :attr:`wheel_spin_inertia`).
        """
        qm = self.model_configuration(self._q(q))
        M = pin.crba(self.model, self.data, qm)
        M = np.triu(M) + np.triu(M, 1).T
        return M[np.ix_(self._q_in_v, self._q_in_v)]

    def nonlinear_effects(self, q: object, qdot: object) -> np.ndarray:
        """V(q, qdot) + G(q) over q, (nq,) [N, N m] (eq. 6); an axisymmetric wheel's spin adds nothing here."""
        qm = self.model_configuration(self._q(q))
        vm = np.zeros(self.model.nv)
        vm[self._q_in_v] = as_vector("qdot", qdot, self.nq)
        return pin.nonLinearEffects(self.model, self.data, qm, vm)[self._q_in_v].copy()

    def gravity(self, q: object) -> np.ndarray:
        """G(q) over q, (nq,) [N, N m] (eq. 6; appendix)."""
        qm = self.model_configuration(self._q(q))
        return pin.computeGeneralizedGravity(self.model, self.data, qm)[self._q_in_v].copy()

    def kinetic_energy(self, q: object, v: object) -> float:
        """T [J] at (q, v), the wheels' spin included (eq. 19, corrected)."""
        q, v = self._qv(q, v)
        return float(pin.computeKineticEnergy(self.model, self.data, self.model_configuration(q), self.velocity_map(q) @ v))

    def potential_energy(self, q: object) -> float:
        """U [J], zero at z = 0 (eq. 20, corrected; constants included)."""
        return float(pin.computePotentialEnergy(self.model, self.data, self.model_configuration(self._q(q))))

    def energy(self, q: object, v: object) -> float:
        """T + U [J] at (q, v)."""
        q, v = self._qv(q, v)
        return self.energy_unchecked(q, v)

    # ------------------------------------------------------------------ constraint
    def constraint_matrix(self, q: object) -> np.ndarray:
        """A(q), (1, nq) (eq. 2)."""
        return self.drive.constraint_matrix(self._q(q))

    def S(self, q: object) -> np.ndarray:
        """S(q), (nq, nv), qdot = S v (eq. 3)."""
        return self.drive.S(self._q(q))

    def S_dot(self, q: object, v: object) -> np.ndarray:
        """dS/dt at (q, v), (nq, nv)."""
        q, v = self._qv(q, v)
        return self.drive.S_dot(q, v)

    def B(self, q: object) -> np.ndarray:
        """B(q), (nq, nv): the generalised forces over q of tau, corrected with its phi row (errata E6)."""
        return self.drive.B(self._q(q))

    # ------------------------------------------------------------------ dynamics
    def reduced_dynamics(self, q: object, v: object) -> ReducedDynamics:
        """Eq. 7 at (q, v): Mbar, Vbar, Gbar, Bbar (see :meth:`reduced_dynamics_unchecked`).

        Three Pinocchio calls (crba, rnea, computeGeneralizedGravity) and compiled projections
        (:func:`mobman_pin.dynamics.kernels.reduced_terms`).
        """
        if not (
            type(q) is np.ndarray and type(v) is np.ndarray and q.dtype == _F64 and v.dtype == _F64
            and q.shape == (self.nq,) and v.shape == (self.nv,)
        ):  # fmt: skip
            q, v = self._qv(q, v)  # float arrays of the right shapes pass; a NaN is caught on the result
        out, finite = self._reduced_kernel(q, v)
        if not finite:
            self._qv(q, v)  # names the bad entry
        return out

    def reduced_dynamics_kernel(self, q: np.ndarray, v: np.ndarray) -> ReducedDynamics:
        """:meth:`reduced_dynamics_unchecked` by crba, rnea, the gravity and :mod:`mobman_pin.dynamics.kernels`; unchecked.

        Bbar is a shared read-only identity.
        """
        return self._reduced_kernel(q, v)[0]

    def _reduced_kernel(self, q: np.ndarray, v: np.ndarray) -> tuple[ReducedDynamics, bool]:
        qm, vm, am = kernels.model_inputs(q, v, self._q_template, self._layout, self._drive_consts)
        M = pin.crba(self.model, self.data, qm)
        h = pin.rnea(self.model, self.data, qm, vm, am)
        G = pin.computeGeneralizedGravity(self.model, self.data, qm)
        Mbar, Vbar, Gbar, finite = kernels.reduced_terms(M, h, G, q[2], self._layout, self._drive_consts)
        return ReducedDynamics(Mbar, Vbar, Gbar, self._identity), finite

    def forward_dynamics(self, q: object, v: object, tau: object) -> np.ndarray:
        """v' from eq. 7: Mbar v' = Bbar tau - Vbar - Gbar, (nv,) [rad/s^2, m/s^2].

        Two Pinocchio calls (crba, rnea) and two compiled kernels
        (:mod:`mobman_pin.dynamics.kernels`). Float arrays of the right shapes pass a
        cheap check; anything else, or a result that is not finite, goes
        through the full checks, which name the bad input.
        """
        nq, nv = self.nq, self.nv
        if not (
            type(q) is np.ndarray and type(v) is np.ndarray and type(tau) is np.ndarray
            and q.dtype == _F64 and v.dtype == _F64 and tau.dtype == _F64
            and q.shape == (nq,) and v.shape == (nv,) and tau.shape == (nv,)
        ):  # fmt: skip
            q, v = self._qv(q, v)
            tau = as_vector("tau", tau, nv)
        out = self.forward_dynamics_kernel(q, v, tau)
        if not math.isfinite(out.sum()):
            self._qv(q, v)
            as_vector("tau", tau, nv)
            raise InputError(f"forward_dynamics: the reduced mass matrix is not positive definite at q = {np.asarray(q).tolist()}")
        return out

    def forward_dynamics_batch(self, Q: object, V: object, T: object) -> np.ndarray:
        """v' of eq. 7 at N states at once: Q (N, nq), V and T (N, nv) -> (N, nv).

        The inputs are checked once for the whole batch, then each state costs
        :meth:`forward_dynamics_kernel` (two Pinocchio calls and two compiled kernels).

        Raises:
            InputError: a wrong shape, a non-finite entry (its row and column named), or a state
                where the reduced mass matrix is not positive definite.
        """
        Q = as_rows("Q", Q, self.nq)
        n = Q.shape[0]
        V, T = as_rows("V", V, self.nv, n), as_rows("T", T, self.nv, n)
        out = np.empty((n, self.nv))
        kernel = self.forward_dynamics_kernel
        for i in range(n):
            out[i] = kernel(Q[i], V[i], T[i])
        if not math.isfinite(out.sum()):
            bad = int(np.flatnonzero(~np.isfinite(out).all(axis=1))[0])
            raise InputError(f"forward_dynamics_batch: the reduced mass matrix is not positive definite at row {bad}, q = {Q[bad].tolist()}")
        return out

    def forward_dynamics_kernel(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """v' of eq. 7 without input checks, by crba, rnea and :mod:`mobman_pin.dynamics.kernels` (NaN if Mbar is singular)."""
        qm, vm, am = kernels.model_inputs(q, v, self._q_template, self._layout, self._drive_consts)
        M = pin.crba(self.model, self.data, qm)
        h = pin.rnea(self.model, self.data, qm, vm, am)
        return kernels.reduced_solve(M, h, tau, q[2], self._layout, self._drive_consts)

    # ------------------------------------------------------------------ output X
    def _frames(self, q: np.ndarray) -> None:
        pin.framesForwardKinematics(self.model, self.data, self.model_configuration(q))

    def end_effector(self, q: object) -> np.ndarray:
        """Position of the end effector A, (3,) [m], in the world frame (eq. 4, corrected)."""
        self._frames(self._q(q))
        return self.data.oMf[self.ee_frame_id].translation.copy()

    def base_point(self, q: object) -> np.ndarray:
        """The base output point P + L (cos phi, sin phi), (2,) [m], world frame."""
        self._frames(self._q(q))
        return self.data.oMf[self.look_ahead_frame_id].translation[:2].copy()

    def output(self, q: object) -> np.ndarray:
        """X = [x_A, y_A, z_A, x_L, y_L], (5,) [m] (eq. 5, with the look-ahead point)."""
        self._frames(self._q(q))
        return np.concatenate([self.data.oMf[self.ee_frame_id].translation, self.data.oMf[self.look_ahead_frame_id].translation[:2]])

    def output_jacobian(self, q: object) -> np.ndarray:
        """J(q), (5, nv), with X' = J v (eq. 5)."""
        q = self._q(q)
        return self.output_kinematics_unchecked(q, np.zeros(self.nv))[1]

    def output_jacobian_dot(self, q: object, v: object) -> np.ndarray:
        """dJ/dt at (q, v), (5, nv), exact (no finite difference).

        Pinocchio's Jacobian time variation in the WORLD frame is the true time
        derivative of the spatial Jacobian; the point Jacobian Jp = Jv - [p]x Jw
        then has d/dt Jp = dJv - [p']x Jw - [p]x dJw. (LOCAL_WORLD_ALIGNED's
        time variation is not d/dt of the point Jacobian.)
        """
        q, v = self._qv(q, v)
        return self.output_kinematics_unchecked(q, v)[2]

    def point_jacobian(self, q: object, joint_id: int, point: object) -> np.ndarray:
        """(3, nv): the world point ``point`` [m] moving with joint ``joint_id`` has velocity J v at q."""
        q = self._q(q)
        if isinstance(joint_id, bool) or not isinstance(joint_id, (int, np.integer)) or not 0 < int(joint_id) < self.model.njoints:
            raise InputError(f"joint_id must be an integer in 1..{self.model.njoints - 1}, got {joint_id!r}")
        pin.computeJointJacobians(self.model, self.data, self.model_configuration(q))
        return self.joint_jacobian_unchecked(int(joint_id), as_vector("point", point, 3), self.velocity_map(q))

    def task_space_dynamics(self, q: object, v: object) -> TaskSpaceDynamics:
        """Eq. 8 (corrected) at (q, v): M = Mbar J^-1, V = Vbar - Mbar J^-1 Jdot v, G, B.

        Raises:
            InputError: if J is not square, or its smallest singular value
                (wheel columns as rim speed) is below ``SINGULAR_THRESHOLD``.
        """
        if not (
            type(q) is np.ndarray and type(v) is np.ndarray and q.dtype == _F64 and v.dtype == _F64
            and q.shape == (self.nq,) and v.shape == (self.nv,) and math.isfinite(q.sum() + v.sum())
        ):  # fmt: skip
            q, v = self._qv(q, v)
        X, J, Jdot = self.output_kinematics_unchecked(q, v)
        if J.shape[0] != J.shape[1]:
            raise InputError(
                f"eq. 8 needs a square J: the output has {J.shape[0]} entries and the robot {J.shape[1]} reduced velocities"
            )
        smin = kernels.sigma_min(J, self._column_scale)
        if not smin > SINGULAR_THRESHOLD:
            raise InputError(
                f"the output Jacobian J is singular at q={q.tolist()} (sigma_min = {smin:.3g}, "
                f"threshold {SINGULAR_THRESHOLD:g}): eq. 8 cannot be formed"
            )
        rd = self.reduced_dynamics_kernel(q, v)
        M, V = kernels.task_space_terms(rd.Mbar, rd.Vbar, J, Jdot @ v)
        return TaskSpaceDynamics(M, V, rd.Gbar, rd.Bbar)


_F64 = np.dtype(np.float64)


def _spd_solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A^-1 b for a symmetric positive-definite A (Cholesky)."""
    L = np.linalg.cholesky(A)
    return np.linalg.solve(L.T, np.linalg.solve(L, b))
