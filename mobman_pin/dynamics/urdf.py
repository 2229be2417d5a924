"""Reading a differential-drive URDF: meshes, passive joints, wheel geometry, inertia checks.

Everything here works on the URDF's XML (``xml.etree``) and on Pinocchio's
fixed-base model of it; :mod:`mobman_pin.dynamics.model` uses the results to build the
dynamic model. Nothing here needs ROS or any environment variable.

Mesh files (``package://NAME/...``, relative paths, ``file://``) are resolved to
absolute paths against, in order: the ``package_dirs`` given, the URDF's own
folder and its parents, ``ROS_PACKAGE_PATH``, and the install folders of the
robot packages that :mod:`mobman_pin.dynamics.robots` knows. A ``package://``
path stays inside its package and a relative path inside the URDF's package
(its nearest folder with a ``package.xml``, else the folder above its own: the
usual ``urdf/`` beside ``meshes/``): ``..`` out of them is refused, since meshes
go into HTML pages that people share.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from ..exceptions import DescriptionError, DescriptionWarning, InertiaWarning
from .packages import package_search_dirs

#: tolerance on the angle between the two wheel axes, and between an axis and the floor [rad]
AXIS_TOLERANCE = 1e-3
#: largest distance of a wheel's centre of mass from its axis [m]
WHEEL_COM_TOLERANCE = 1e-4
#: largest asymmetry of a wheel's inertia about its axis, relative to its largest moment
WHEEL_INERTIA_TOLERANCE = 1e-3
#: how far the wheel centres may differ along the driving direction or in height [m]
WHEEL_OFFSET_TOLERANCE = 1e-3


# ---------------------------------------------------------------- meshes
class MeshNotFound(DescriptionError):
    """A mesh file that is not where the URDF says (a visual one only warns: :func:`resolve_meshes`)."""


def search_dirs(urdf_path: Path, package_dirs: str | os.PathLike[str] | Sequence[str | os.PathLike[str]] | None) -> list[Path]:
    """The folders searched for ``package://`` meshes, in order (see the module doc)."""
    if package_dirs is None:
        given: list[Path] = []
    elif isinstance(package_dirs, (str, os.PathLike)):
        given = [Path(package_dirs)]
    elif isinstance(package_dirs, Iterable):
        given = [Path(p) for p in package_dirs]
    else:
        raise DescriptionError(f"package_dirs must be a path or a list of paths, got {package_dirs!r}")
    dirs = list(given)
    dirs += list(urdf_path.resolve().parents)
    dirs += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    dirs += package_search_dirs()
    seen, out = set(), []
    for d in dirs:
        if d not in seen:
            seen.add(d)
            out.append(d)
    return out


def resolve_mesh(filename: str, urdf_dir: Path, dirs: Sequence[Path]) -> Path:
    """The absolute path of a URDF mesh reference, or raise :class:`DescriptionError`."""
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        package, _, sub = rest.partition("/")
        tried = []
        for d in dirs:
            for root, candidate in ((d / package, d / package / sub), (d, d / sub)) if d.name == package else ((d / package, d / package / sub),):
                tried.append(str(candidate.parent))
                if candidate.is_file():
                    return _inside(candidate, root, filename, f"its package {package!r} (at {root.resolve()})")
        found = [d / package for d in dirs if (d / package).is_dir()] + [d for d in dirs if d.name == package and d.is_dir()]
        if found:  # the package is there: the file is what is missing
            raise MeshNotFound(
                f"mesh {filename!r} not found: package {package!r} is at {str(found[0])!r}, but it has no {sub!r}"
                + (f" (nor do its other copies {[str(f) for f in found[1:]]})" if len(found) > 1 else "")
            )
        raise MeshNotFound(
            f"mesh {filename!r} not found: looked for package {package!r} in {[str(d) for d in dirs]}; "
            "pass package_dirs= (--package-dir) with the folder that holds the package"
        )
    path = Path(filename[len("file://") :] if filename.startswith("file://") else filename)
    relative = not path.is_absolute()
    if relative:
        path = urdf_dir / path
    if not path.is_file():
        raise MeshNotFound(f"mesh {filename!r} not found: looked for {path} (relative to the URDF's folder {urdf_dir})")
    if relative:  # an absolute path is the author's own choice; a relative one stays in the URDF's package
        root = package_root(urdf_dir, up=1)
        return _inside(path, root, filename, f"the URDF's {'package' if (root / 'package.xml').is_file() else 'tree'} {root}")
    return path.resolve()


def package_root(folder: Path, up: int = 0) -> Path:
    """The package a file in ``folder`` belongs to (resolved).

    The nearest folder at or above ``folder`` holding a ``package.xml``, else the folder ``up``
    levels above ``folder`` (1 for a URDF in the usual ``urdf/`` beside ``meshes/``).
    """
    folder = folder.resolve()
    for d in (folder, *folder.parents):
        if (d / "package.xml").is_file():
            return d
    return ([folder, *folder.parents])[min(up, len(folder.parents))]


def _inside(path: Path, root: Path, filename: str, where: str) -> Path:
    """``path`` resolved, if it lies inside ``root``; a file outside is refused (it would go into a shared page)."""
    resolved = path.resolve()
    if not resolved.is_relative_to(root.resolve()):
        raise DescriptionError(f"mesh {filename!r} resolves to {resolved}, outside {where}: a mesh is read only from "
                               "inside its package (name a file inside it, or give the path absolute)")  # fmt: skip
    return resolved


def resolve_meshes(root: ElementTree.Element, urdf_path: Path, package_dirs=None) -> None:
    """Rewrite every ``<mesh filename=...>`` of ``root`` to an absolute path, in place.

    A collision mesh that is missing is an error; a visual mesh that is missing only changes the
    pictures (the dynamics and the distances use the collision geometry): it is drawn as the link's
    collision geometry instead (none if the link has none), with a :class:`DescriptionWarning`.

    Raises:
        DescriptionError: a collision mesh not found, or one outside its package (:func:`resolve_mesh`).
    """
    dirs = search_dirs(urdf_path, package_dirs)
    here = urdf_path.resolve().parent
    for link in root.findall("link"):
        for tag in ("collision", "visual"):
            for el in link.findall(tag):
                for mesh in el.iter("mesh"):
                    name = mesh.get("filename")
                    if not name:
                        continue
                    try:
                        mesh.set("filename", str(resolve_mesh(name, here, dirs)))
                    except MeshNotFound:
                        if tag == "collision":
                            raise
                        _draw_as_collision(link, el, name, urdf_path)
    for mesh in root.iter("mesh"):  # meshes outside links (none in a valid URDF): as before
        name = mesh.get("filename")
        if name and not Path(name).is_absolute():
            mesh.set("filename", str(resolve_mesh(name, here, dirs)))


def _draw_as_collision(link: ElementTree.Element, visual: ElementTree.Element, name: str, urdf_path: Path) -> None:
    """Replace a visual whose mesh is missing by a copy of the link's first collision geometry (or remove it), warning."""
    import copy

    collision = link.find("collision/geometry")
    old = visual.find("geometry")
    if old is not None:
        visual.remove(old)
    if collision is not None:
        visual.append(copy.deepcopy(collision))
        instead = f"drawn as its collision {next(iter(collision)).tag if len(collision) else 'geometry'}"
    else:
        link.remove(visual)
        instead = "not drawn (the link has no collision geometry)"
    warnings.warn(f"{urdf_path}: link {link.get('name', '')!r}: visual mesh {name!r} not found; {instead} (the dynamics and the "
                  "distances use the collision geometry only)", DescriptionWarning, stacklevel=4)  # fmt: skip


# ---------------------------------------------------------------- joints
@dataclass(frozen=True)
class JointInfo:
    """What the URDF says of one joint."""

    name: str
    type: str  #: revolute, continuous, prismatic, fixed, floating, planar
    parent: str
    child: str
    lower: float  #: position limit (-inf if none) [rad or m]
    upper: float
    effort: float  #: effort limit (inf if none) [N m or N]
    velocity: float  #: velocity limit (inf if none)
    mimic: bool


def _limit(el: ElementTree.Element | None, key: str, default: float) -> float:
    if el is None or el.get(key) is None:
        return default
    try:
        return float(el.get(key))  # type: ignore[arg-type]
    except ValueError:
        return default


def joints(root: ElementTree.Element) -> dict[str, JointInfo]:
    """The joints of a URDF, by name, in file order."""
    out = {}
    for j in root.findall("joint"):
        lim = j.find("limit")
        kind = j.get("type", "")
        limited = kind in ("revolute", "prismatic")
        out[j.get("name", "")] = JointInfo(
            name=j.get("name", ""),
            type=kind,
            parent=j.find("parent").get("link", ""),  # type: ignore[union-attr]
            child=j.find("child").get("link", ""),  # type: ignore[union-attr]
            lower=_limit(lim, "lower", -np.inf) if limited else -np.inf,
            upper=_limit(lim, "upper", np.inf) if limited else np.inf,
            effort=_limit(lim, "effort", np.inf) if lim is not None else np.inf,
            velocity=_limit(lim, "velocity", np.inf) if lim is not None else np.inf,
            mimic=j.find("mimic") is not None,
        )
    return out


def root_link(root: ElementTree.Element) -> str:
    """The name of the URDF's root link (the one that is no joint's child)."""
    children = {j.find("child").get("link") for j in root.findall("joint")}  # type: ignore[union-attr]
    roots = [link.get("name", "") for link in root.findall("link") if link.get("name") not in children]
    if len(roots) != 1:
        raise DescriptionError(f"the URDF must have exactly one root link, got {roots}")
    return roots[0]


def path_to(info: Mapping[str, JointInfo], link: str) -> list[str]:
    """Names of the joints from the root link down to ``link``, root first."""
    by_child = {j.child: j for j in info.values()}
    out = []
    while link in by_child:
        j = by_child[link]
        out.append(j.name)
        link = j.parent
    return out[::-1]


#: why a joint is locked by default (``MobileManipulator.lock_reasons``)
SUSPENSION = "between the root and a wheel (suspension)"
MIMIC = "mimic joint"
UNACTUATED = "no actuator (effort limit 0)"
HAND = "below the end effector (hand)"
CASTER = "caster (continuous, on the base, off the arm)"
GIVEN = "locked_joints"


def passive_joints(info: Mapping[str, JointInfo], wheel_joints: Sequence[str], ee_link: str | None = None) -> dict[str, str]:
    """The joints locked by default, in file order, with the reason.

    - every movable joint between the root link and a wheel (suspensions);
    - a mimic joint, and a joint with an effort limit of 0 (no actuator);
    - every joint below the last movable joint on the path to ``ee_link`` that is not on it
      (hands and fingers: they move with the end effector and are no task's);
    - a caster: a continuous joint off the path to ``ee_link`` whose movable joints above are all
      locked by default (it hangs from the base). A continuous joint on the arm is an arm joint
      (TIAGo's and many 7-DoF arms' roll joints are continuous).

    ``ee_link``: the end effector's link (None: no arm path is known, and no joint is a hand's).
    """
    wheels = set(wheel_joints)
    on_wheel_path = {n for w in wheel_joints for n in path_to(info, info[w].child) if n not in wheels}
    to_ee = path_to(info, ee_link) if ee_link is not None else []
    ee_path = set(to_ee)
    arm = [n for n in to_ee if info[n].type != "fixed"]
    wrist = arm[-1] if arm else None
    reasons: dict[str, str] = {}
    # parents before children, so that a caster's swivel is decided before its wheel
    for j in sorted(info.values(), key=lambda j: len(path_to(info, j.child))):
        if j.name in wheels or j.type == "fixed":
            continue
        above = [n for n in path_to(info, j.parent) if info[n].type != "fixed"]
        if j.name in on_wheel_path:
            reasons[j.name] = SUSPENSION
        elif j.mimic:
            reasons[j.name] = MIMIC
        elif j.effort == 0.0:
            reasons[j.name] = UNACTUATED
        elif wrist is not None and j.name not in ee_path and wrist in above:
            reasons[j.name] = HAND
        elif j.type == "continuous" and j.name not in ee_path and all(n in reasons or n in wheels for n in above):
            reasons[j.name] = CASTER
    return {n: reasons[n] for n in info if n in reasons}


def default_lock_value(j: JointInfo) -> float:
    """0 clipped into the joint's range: where a passive joint is locked unless told otherwise."""
    return float(np.clip(0.0, j.lower, j.upper))


# ---------------------------------------------------------------- wheels
def _origin(el: ElementTree.Element | None) -> np.ndarray:
    """The 4x4 transform of an ``<origin>`` element (identity if absent)."""
    T = np.eye(4)
    if el is None:
        return T
    xyz = [float(x) for x in el.get("xyz", "0 0 0").split()]
    r, p, y = (float(x) for x in el.get("rpy", "0 0 0").split())
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    T[:3, :3] = np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )
    T[:3, 3] = xyz
    return T


def wheel_radius_from_geometry(link: ElementTree.Element, axis: np.ndarray) -> float | None:
    """The radius of a wheel link about ``axis`` (its joint axis, link frame), from its geometry.

    A cylinder's or a sphere's radius (collision geometry first), else the
    largest distance of a mesh vertex from the axis (visual meshes first:
    collision meshes are often boxes or hulls); None if neither exists. A
    primitive is the URDF's own number: tiago_dual's wheels are collision
    spheres of 0.0985 m, whose visual mesh reaches 0.09831 m.
    """
    a = axis / np.linalg.norm(axis)
    for tag in ("collision", "visual"):
        for el in link.findall(tag):
            for kind in ("cylinder", "sphere"):
                prim = el.find(f"geometry/{kind}")
                if prim is not None and prim.get("radius"):
                    return float(prim.get("radius"))  # type: ignore[arg-type]
    for tag in ("visual", "collision"):
        for el in link.findall(tag):
            mesh = el.find("geometry/mesh")
            if mesh is None or not mesh.get("filename"):
                continue
            try:
                import trimesh

                m = trimesh.load(mesh.get("filename"), force="mesh")
            except Exception as exc:  # trimesh raises many types; name the file
                raise DescriptionError(f"cannot read the wheel mesh {mesh.get('filename')}: {exc}") from exc
            scale = np.array([float(s) for s in mesh.get("scale", "1 1 1").split()])
            T = _origin(el.find("origin"))
            pts = (np.asarray(m.vertices) * scale) @ T[:3, :3].T + T[:3, 3]  # type: ignore[attr-defined]
            radial = pts - np.outer(pts @ a, a)
            return float(np.max(np.linalg.norm(radial, axis=1)))
    return None


def check_wheel_inertia(name: str, mass: float, lever: np.ndarray, inertia: np.ndarray, axis: np.ndarray) -> None:
    """Refuse a wheel whose dynamics would depend on its angle (the angle is not state).

    Args:
        name: the wheel link, for the message.
        mass: [kg].
        lever: the centre of mass in the joint frame [m].
        inertia: (3, 3) about the centre of mass, joint frame [kg m^2].
        axis: the joint axis, joint frame.
    """
    a = axis / np.linalg.norm(axis)
    off_axis = float(np.linalg.norm(lever - (lever @ a) * a))
    if mass > 0.0 and off_axis > WHEEL_COM_TOLERANCE:
        raise DescriptionError(
            f"wheel link {name!r}: its centre of mass is {off_axis:.3g} m off its axis "
            f"(at most {WHEEL_COM_TOLERANCE:g} m): the dynamics would depend on the wheel angle"
        )
    # inertia in a frame whose third axis is a: the transverse block must be isotropic, the couplings zero
    u = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    Rw = np.column_stack([u, np.cross(a, u), a])
    I = Rw.T @ inertia @ Rw
    scale = float(np.max(np.abs(np.linalg.eigvalsh(inertia)))) if mass > 0.0 else 0.0
    if scale == 0.0:
        return
    transverse = float(np.hypot(I[0, 0] - I[1, 1], 2.0 * I[0, 1]))
    coupling = float(np.hypot(I[0, 2], I[1, 2]))
    worst = max(transverse, coupling) / scale
    if worst > WHEEL_INERTIA_TOLERANCE:
        raise DescriptionError(
            f"wheel link {name!r}: its inertia is not symmetric about its axis (asymmetry {worst:.3g} of its largest "
            f"moment, at most {WHEEL_INERTIA_TOLERANCE:g}): the dynamics would depend on the wheel angle"
        )


# ---------------------------------------------------------------- the tree and the inertial values, from the text
#: the most movable joints a URDF may have: Pinocchio's data grows as about 33 nv^3 bytes on a chain
#: (measured: 2.1 GB at nv = 405), and a model is built three times
MAX_MOVABLE_JOINTS = 300
#: bytes of one Pinocchio data per nv^3, measured on chains of 100 to 400 joints
DATA_BYTES_PER_NV3 = 33


def check_tree(root: ElementTree.Element, source: Path) -> None:
    """Refuse what makes the URDF not a tree, or too large to build.

    Raises:
        DescriptionError: naming the duplicate, the loop or the missing link; or the number of movable joints
            and the memory they would need, above :data:`MAX_MOVABLE_JOINTS`.
    """
    movable = sum(1 for j in root.findall("joint") if j.get("type", "fixed") != "fixed")
    if movable > MAX_MOVABLE_JOINTS:
        need = DATA_BYTES_PER_NV3 * float(movable + 3) ** 3 / 2**30
        raise DescriptionError(
            f"{source}: {movable} movable joints, more than the {MAX_MOVABLE_JOINTS} a model is built for (Pinocchio's "
            f"data alone would need about {need:.3g} GiB); fix the unused joints in the URDF (type=\"fixed\")"
        )
    seen: set[str] = set()
    for link in root.findall("link"):
        name = link.get("name", "")
        if name in seen:
            raise DescriptionError(f"{source}: two links are named {name!r}; link names must be unique")
        seen.add(name)
    names: set[str] = set()
    parent_of: dict[str, str] = {}
    for j in root.findall("joint"):
        name = j.get("name", "")
        if name in names:
            raise DescriptionError(f"{source}: two joints are named {name!r}; joint names must be unique")
        names.add(name)
        parent, child = j.find("parent"), j.find("child")
        if parent is None or child is None or not parent.get("link") or not child.get("link"):
            raise DescriptionError(f"{source}: joint {name!r} needs a <parent link=...> and a <child link=...>")
        for role, link_name in (("parent", parent.get("link", "")), ("child", child.get("link", ""))):
            if link_name not in seen:
                raise DescriptionError(f"{source}: joint {name!r} names the {role} link {link_name!r}, which the URDF does not define")
        c = child.get("link", "")
        if c in parent_of:
            raise DescriptionError(
                f"{source}: link {c!r} is the child of two joints, {parent_of[c]!r} and {name!r}: a kinematic loop, "
                "which a URDF cannot describe (keep one joint)"
            )
        parent_of[c] = name


#: the joint types a model is built from: one coordinate each (or none)
ONE_COORDINATE = ("revolute", "continuous", "prismatic", "fixed")


def check_joints(root: ElementTree.Element, source: Path) -> None:
    """Refuse a joint the model cannot hold as one coordinate, a mimic of no joint, or limits that are not limits.

    Raises:
        DescriptionError: a planar or floating joint (several coordinates: Pinocchio's joint has 3 or 7,
            the public q one), an unknown type, a ``<mimic>`` naming a joint the URDF does not define, a
            limit that is not a number, lower > upper, or a negative effort or velocity limit.
    """
    names = {j.get("name", "") for j in root.findall("joint")}
    for j in root.findall("joint"):
        name, kind = j.get("name", ""), j.get("type", "")
        if kind in ("planar", "floating"):
            raise DescriptionError(
                f"{source}: joint {name!r} is {kind} ({3 if kind == 'planar' else 6} degrees of freedom): each joint above the "
                "base is one coordinate here (revolute, continuous or prismatic); make it fixed, or split it into single-axis joints"
            )
        if kind not in ONE_COORDINATE:
            raise DescriptionError(f"{source}: joint {name!r} has type {kind!r}: expected one of {list(ONE_COORDINATE)}")
        mimic = j.find("mimic")
        if mimic is not None and mimic.get("joint", "") not in names:
            raise DescriptionError(f"{source}: joint {name!r} mimics {mimic.get('joint', '')!r}, which the URDF does not define")
        lim = j.find("limit")
        if lim is None or kind == "fixed":
            continue
        where = f"joint {name!r} <limit>"
        values = {key: _number(lim, key, where, source) for key in ("lower", "upper", "effort", "velocity") if lim.get(key) is not None}
        if kind != "continuous" and values.get("lower", 0.0) > values.get("upper", 0.0):
            raise DescriptionError(f"{source}: {where} lower={lim.get('lower')} > upper={lim.get('upper')}: expected lower <= upper "
                                   f"[{'m' if kind == 'prismatic' else 'rad'}]")  # fmt: skip
        for key in ("effort", "velocity"):
            if values.get(key, 0.0) < 0:
                raise DescriptionError(f"{source}: {where} {key}={lim.get(key)}: expected a limit >= 0")


#: the sizes of a URDF primitive shape
SHAPE_SIZES = {"cylinder": ("radius", "length"), "sphere": ("radius",), "capsule": ("radius", "length")}


def check_shapes(root: ElementTree.Element, source: Path) -> None:
    """Refuse a primitive shape whose size is not a positive number (a wheel of radius -0.1 m).

    Raises:
        DescriptionError: naming the link, the shape, the attribute and its value.
    """
    for link in root.findall("link"):
        for tag in ("collision", "visual"):
            for el in link.findall(tag):
                geometry = el.find("geometry")
                for shape in () if geometry is None else geometry:
                    where = f"link {link.get('name', '')!r} {tag} <{shape.tag}>"
                    if shape.tag == "box":
                        sizes = shape.get("size", "").split()
                        if len(sizes) != 3 or not all(_positive(x) for x in sizes):
                            raise DescriptionError(f"{source}: {where} size={shape.get('size')!r}: expected three sizes > 0 [m]")
                    for key in SHAPE_SIZES.get(shape.tag, ()):
                        if not _positive(shape.get(key, "")):
                            raise DescriptionError(f"{source}: {where} {key}={shape.get(key)!r}: expected a size > 0 [m]")


def _positive(text: str) -> bool:
    try:
        return math.isfinite(value := float(text)) and value > 0
    except ValueError:
        return False


def _number(el: ElementTree.Element, key: str, where: str, source: Path) -> float:
    text = el.get(key, "0")
    try:
        value = float(text)
    except ValueError:
        raise DescriptionError(f"{source}: {where} {key}={text!r} is not a number") from None
    if not math.isfinite(value):
        raise DescriptionError(f"{source}: {where} {key}={text!r}: expected a finite number")
    return value


def check_inertials(root: ElementTree.Element, source: Path) -> None:
    """Refuse an ``<inertial>`` whose values cannot be simulated, read from the text before urdfdom drops them.

    urdfdom drops an inertial with a NaN mass (the link becomes massless and the run goes on), and
    accepts NaN moments. A negative moment is judged on the rigid body the link belongs to, once the
    fixed joints are folded (see ``MobileManipulator``): a tiny one on a link fused into a heavy body is
    harmless (TIAGo's antenna links have -3.5e-8 kg m^2).

    Raises:
        DescriptionError: a mass or inertia entry that is not a finite number, or a negative mass;
            names the link and the value.
    """
    for link in root.findall("link"):
        el = link.find("inertial")
        if el is None:
            continue
        where = f"link {link.get('name', '')!r}:"
        mass_el, I_el = el.find("mass"), el.find("inertia")
        if mass_el is not None:
            mass = _number(mass_el, "value", f"{where} mass", source)
            if mass < 0.0:
                raise DescriptionError(f"{source}: {where} mass value={mass_el.get('value')!r}: expected a mass >= 0 [kg]")
        if I_el is not None:
            for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                _number(I_el, k, f"{where} inertia", source)


# ---------------------------------------------------------------- inertia checks
@dataclass(frozen=True)
class InertiaProblem:
    """One link whose inertia is not physical."""

    link: str
    problem: str  #: "not positive definite" or "triangle inequality"
    amount: float  #: by how much [kg m^2]: the most negative moment, or I3 - (I1 + I2)

    def __str__(self) -> str:
        return f"{self.link} ({self.problem}, by {self.amount:.3g} kg m^2)"


def inertia_problems(root: ElementTree.Element) -> list[InertiaProblem]:
    """Links whose ``<inertial>`` is not positive definite or breaks the triangle inequality."""
    out = []
    for link in root.findall("link"):
        el = link.find("inertial")
        if el is None:
            continue
        mass_el, I_el = el.find("mass"), el.find("inertia")
        mass = float(mass_el.get("value", "0")) if mass_el is not None else 0.0
        if I_el is None:
            continue
        g = {k: float(I_el.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        I = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]], [g["ixz"], g["iyz"], g["izz"]]])
        if mass == 0.0 and not I.any():
            continue  # explicitly massless
        e = np.sort(np.linalg.eigvalsh(I))
        name = link.get("name", "")
        if e[0] <= 0.0:
            out.append(InertiaProblem(name, "not positive definite", float(e[0])))
        elif e[2] > e[0] + e[1] * (1.0 + 1e-9):
            out.append(InertiaProblem(name, "triangle inequality", float(e[2] - e[0] - e[1])))
    return out


def report_inertia(problems: Sequence[InertiaProblem], source: Path, strict: bool) -> None:
    """Warn (or with ``strict`` raise) about unphysical link inertias."""
    if not problems:
        return
    text = f"{source}: {len(problems)} link(s) with unphysical inertia: {', '.join(str(p) for p in problems)}"
    if strict:
        raise DescriptionError(text + " (strict=True)")
    warnings.warn(text + "; MuJoCo refuses such links, Pinocchio accepts them", InertiaWarning, stacklevel=4)
