"""The paper robot with unequal wheels: the right one's radius 0.103 m, the left one's 0.1 m (3 % apart)."""

from __future__ import annotations

import warnings
from pathlib import Path

from mobman_pin import MobileManipulator
from mobman_pin.dynamics.description import default_urdf_path

#: the wheels' radii [m], as the URDF below writes them (right, left)
RADII = (0.103, 0.1)
CYLINDER = '<cylinder length="0.04000000000000001" radius="0.1"/>'


def urdf_text() -> str:
    """The paper's URDF with the right wheel's two cylinders (visual, collision) at RADII[0]."""
    text = default_urdf_path().read_text()
    right = text.index('<link name="right_wheel">')
    end = text.index("</link>", right)
    wheel = text[right:end]
    assert wheel.count(CYLINDER) == 2, "the paper URDF's right wheel changed"
    return text[:right] + wheel.replace(CYLINDER, CYLINDER.replace('radius="0.1"', f'radius="{RADII[0]}"')) + text[end:]


def robot(folder: Path) -> MobileManipulator:
    """The robot built from :func:`urdf_text` written into ``folder`` (its radius warning silenced)."""
    path = folder / "unequal.urdf"
    path.write_text(urdf_text())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return MobileManipulator.from_urdf(path)
