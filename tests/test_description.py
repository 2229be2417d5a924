"""The xacro description: up to date, loadable without ROS, shipped in the wheel."""

from __future__ import annotations

import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from mobman_pin import DescriptionError, PaperParams
from mobman_pin.dynamics import description

REPO = Path(__file__).resolve().parent.parent


def test_committed_urdf_is_up_to_date():
    committed = (REPO / "urdf" / "mobman.urdf").read_text()
    assert committed == description.render(), "urdf/mobman.urdf is stale: run `python -m mobman_pin.dynamics.description render`"


def test_xacro_defaults_equal_paper_params_defaults():
    text = (REPO / "urdf" / "mobman.urdf.xacro").read_text()
    defaults = {k: float(v) for k, v in re.findall(r'<xacro:arg name="(\w+)" default="([^"]+)"/>', text)}
    expected = PaperParams().as_dict()
    expected.pop("g")
    assert defaults == expected


def test_yourdfpy_loads_rendered_urdf(tmp_path):
    import yourdfpy

    path = tmp_path / "r.urdf"
    path.write_text(description.render(PaperParams(l2=0.7, r2=0.3)))
    robot = yourdfpy.URDF.load(str(path), load_meshes=False)
    assert robot.validate()
    assert {"theta1", "theta2", "theta3", "right_wheel_joint", "left_wheel_joint"} <= set(robot.joint_map)
    # links 2 and 3 are isotropic about their centres of mass at r2, r3 along the link
    inertial = robot.link_map["link2"].inertial
    np.testing.assert_allclose(inertial.origin[:3, 3], [0.3, 0.0, 0.0])
    np.testing.assert_allclose(inertial.inertia, PaperParams().J2 * np.eye(3))


def test_inertias_physically_valid():
    """Every link's principal moments satisfy the triangle inequality (other engines load it too)."""
    import yourdfpy

    robot = yourdfpy.URDF.load(str(description.default_urdf_path()), load_meshes=False)
    checked = 0
    for link in robot.robot.links:
        if link.inertial is None or link.name.endswith("_wheel"):
            continue
        I1, I2, I3 = np.sort(np.linalg.eigvalsh(link.inertial.inertia))
        assert I1 > 0 and I1 + I2 >= I3, link.name
        checked += 1
    assert checked == 4  # the platform and links 1-3


def test_wheels_say_their_mass_to_every_tool(tmp_path):
    """m_w = 0: each wheel has an explicit zero <inertial> (no tool infers 1.26 kg from its cylinder);
    m_w > 0: the inertia of a uniform solid cylinder of radius R and width 0.4 R about its axle (link y).
    """
    import yourdfpy

    for m_w in (0.0, 2.0):
        path = tmp_path / f"mw{m_w}.urdf"
        path.write_text(description.render(PaperParams(m_w=m_w)))
        urdf = yourdfpy.URDF.load(str(path), load_meshes=False)
        for side in ("right", "left"):
            inertial = urdf.link_map[f"{side}_wheel"].inertial
            assert inertial is not None and inertial.mass == m_w
            R, w = 0.1, 0.04
            expected = np.diag([m_w * (3 * R * R + w * w) / 12, m_w * R * R / 2, m_w * (3 * R * R + w * w) / 12])
            np.testing.assert_allclose(inertial.inertia, expected, rtol=1e-12, atol=0)


def test_mujoco_loads_the_urdf():
    """Another engine loads the URDF (through the one adapter the benchmarks use) with the paper's masses."""
    pytest.importorskip("mujoco")
    from mobman_pin.dynamics.mujoco import mujoco_model

    model = mujoco_model(description.default_urdf_path())
    p = PaperParams()
    masses = {model.body(i).name: model.body_mass[i] for i in range(model.nbody)}
    massless = ("world", "right_wheel", "left_wheel", "caster", "A")
    assert masses == pytest.approx({**dict.fromkeys(massless, 0.0), "base_link": p.m0, "link1": p.m1, "link2": p.m2, "link3": p.m3})


def test_missing_and_malformed_xacro(tmp_path):
    with pytest.raises(DescriptionError, match=f"xacro file not found: {tmp_path / 'none.xacro'}"):
        description.render_xacro(tmp_path / "none.xacro")
    bad = tmp_path / "bad.urdf.xacro"
    bad.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="${undefined_sym}"/></robot>')
    with pytest.raises(DescriptionError, match=f"cannot render xacro file {bad}"):
        description.render_xacro(bad)


def test_validate_rejects_non_robot(tmp_path):
    path = tmp_path / "x.urdf"
    path.write_text("<sdf/>")
    with pytest.raises(DescriptionError, match=r"the root element is <sdf>, expected <robot>"):
        description.validate_urdf(path)


def test_wheel_ships_the_urdf_directory(tmp_path):
    """A non-editable install must find the xacro: build the wheel and look inside."""
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp_path), str(REPO)],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("mobman_pin-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {"mobman_pin/urdf/mobman.urdf.xacro", "mobman_pin/urdf/mobman.urdf"} <= names
    assert "mobman_pin/closed_form/_generated.py" in names
    # installed alone (no source tree on the path), the package finds and renders its xacro
    target = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(target)
    code = (
        "import mobman_pin, mobman_pin.dynamics.description as d; "
        f"assert str(d.xacro_path()).startswith({str(target)!r}), d.xacro_path(); "
        "assert 'theta3' in d.render(); print('ok')"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env={"PYTHONPATH": str(target)}, capture_output=True, text=True)
    assert out.stdout.strip() == "ok", out.stderr


def test_rendered_urdfs_do_not_shadow_the_package(tmp_path):
    """The cache folder under the temp directory is not an importable name: Python started there still finds the package."""
    from mobman_pin.dynamics.params import PaperParams

    path = description.rendered_urdf(PaperParams(l2=0.61))
    assert path.parent.name == description.CACHE_FOLDER and not path.parent.name.isidentifier()
    code = "import mobman_pin; assert mobman_pin.__file__ is not None, mobman_pin.__path__; print('ok')"
    out = subprocess.run([sys.executable, "-c", code], cwd=path.parent.parent, capture_output=True, text=True)
    assert out.stdout.strip() == "ok", out.stderr


# ---------------------------------------------------------------- a user's xacro (issue 37)
def test_a_xacro_builds_the_robot_its_args_describe(rng):
    """The packaged xacro through from_urdf: defaults give the packaged URDF's mass matrix; R=0.12 gives 0.12 m wheels."""
    from mobman_pin import MobileManipulator

    urdf = MobileManipulator.from_urdf(description.default_urdf_path())
    xacro = MobileManipulator.from_urdf(description.xacro_path())
    wide = MobileManipulator.from_urdf(description.xacro_path(), xacro_args={"R": 0.12})
    assert (xacro.name, wide.drive.radii, xacro.drive.radii) == ("mobman", (0.12, 0.12), (0.1, 0.1))
    for _ in range(5):
        q = rng.uniform(-1, 1, 6)
        assert np.abs(xacro.reduced_dynamics(q, np.zeros(5)).Mbar - urdf.reduced_dynamics(q, np.zeros(5)).Mbar).max() < 1e-12


def test_a_xacro_finds_its_packages_through_package_dirs(tmp_path):
    """$(find pkg) and package:// of a xacro resolve through package_dirs; a package found nowhere is named."""
    trimesh = pytest.importorskip("trimesh")
    from mobman_pin import MobileManipulator

    shelf = tmp_path / "shelf" / "meshpkg"  # not above the xacro: only package_dirs finds it
    (shelf / "meshes").mkdir(parents=True)
    (shelf / "package.xml").write_text("<package><name>meshpkg</name></package>")
    trimesh.creation.icosphere(subdivisions=2, radius=0.05).export(shelf / "meshes" / "ball.stl")
    xacro = description.xacro_path().read_text().replace(
        '<link name="A">', '<link name="A">\n    <collision><geometry><mesh filename="$(find meshpkg)/meshes/ball.stl"/></geometry></collision>', 1)
    robot_dir = tmp_path / "robot" / "urdf"
    robot_dir.mkdir(parents=True)
    (robot_dir / "r.urdf.xacro").write_text(xacro)
    robot = MobileManipulator.from_urdf(robot_dir / "r.urdf.xacro", package_dirs=[tmp_path / "shelf"])
    assert [g.meshPath for g in robot.collision_model.geometryObjects if g.meshPath.endswith(".stl")] == [str(shelf / "meshes" / "ball.stl")]
    (robot_dir / "r.urdf.xacro").write_text(xacro.replace("$(find meshpkg)", "$(find nowhere_pkg)"))
    with pytest.raises(DescriptionError, match=r"^cannot expand xacro file .*r\.urdf\.xacro: package 'nowhere_pkg' not found \(searched no --package-dir and "
                                               r"the folders above the file; pass the folder that holds it with package_dirs= / --package-dir\)$"):
        MobileManipulator.from_urdf(robot_dir / "r.urdf.xacro")
