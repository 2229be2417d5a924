"""The same URDF in MuJoCo, as an outside reference for the benchmarks and tests.

MuJoCo welds a joint-less URDF root to the world and rejects massless moving
bodies. The planar root is added as slide-x, slide-y, hinge-z joints on the
base. With ``wheels="fixed"`` (for the massless paper wheels) the continuous
joints are welded and MuJoCo's qpos and qvel are the package's q and qdot;
with ``wheels="joints"`` they stay hinges (the wheels need a mass then). The
paper robot's base link is at P with the heading along x, so MuJoCo's root
coordinates are the package's (x, y, phi).
"""

from __future__ import annotations

from pathlib import Path

from ..exceptions import DependencyError


def mujoco_model(urdf_path: str | Path, gravity: float = 9.81, dt: float = 1e-3, wheels: str = "fixed"):
    """A compiled ``mujoco.MjModel`` of the URDF with the planar root (RK4 at ``dt``).

    ``wheels``: ``"fixed"`` welds the continuous joints; ``"joints"`` keeps them.
    """
    try:
        import mujoco
    except ImportError as exc:
        raise DependencyError("the MuJoCo reference needs mujoco: pip install mujoco") from exc
    text = Path(urdf_path).read_text()
    if wheels == "fixed":
        text = text.replace('type="continuous"', 'type="fixed"')
    elif wheels != "joints":
        raise ValueError(f"wheels must be 'fixed' or 'joints', got {wheels!r}")
    head = text.index(">", text.index("<robot")) + 1
    text = text[:head] + '<mujoco><compiler fusestatic="false" discardvisual="true" inertiafromgeom="false"/></mujoco>' + text[head:]
    spec = mujoco.MjSpec.from_string(text)
    base = spec.body("base_link")
    for name, kind, axis in (
        ("x", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0]),
        ("y", mujoco.mjtJoint.mjJNT_SLIDE, [0, 1, 0]),
        ("phi", mujoco.mjtJoint.mjJNT_HINGE, [0, 0, 1]),
    ):
        joint = base.add_joint()
        joint.name, joint.type, joint.axis = name, kind, axis
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.timestep = dt
    spec.option.gravity = [0.0, 0.0, -gravity]
    for geom in spec.geoms:  # no contacts: the benchmark compares the rigid-body dynamics
        geom.contype = geom.conaffinity = 0
    return spec.compile()
