"""The files of the bad-input battery (tests/test_bad_input.py): broken URDFs and scenario files, by name."""

from __future__ import annotations

from mobman_pin.dynamics import description

URDF = description.default_urdf_path().read_text()
L3 = '<mass value="1.0"/>\n      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>'

def urdf(old, new):
    assert old in URDF, old
    return URDF.replace(old, new, 1)

def chain(n):
    parent, extra = "link3", []
    for i in range(n):
        extra.append(f'<link name="x{i}"/><joint name="xj{i}" type="revolute"><parent link="{parent}"/><child link="x{i}"/>'
                     '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>')
        parent = f"x{i}"
    return URDF.replace("</robot>", "".join(extra) + "</robot>")

GOOD = '''name = "s"
duration = 5.0
[start]
x = 0.0
y = 0.0
phi_deg = 0.0
theta_deg = [0.0, 60.0, 120.0]
[goal]
x = 5.0
y = 4.0
phi_deg = 30.0
theta_deg = [60.0, 10.0, 20.0]
'''
SCAN = GOOD + '''[[obstacles]]
kind = "scan"
name = "ball"
sensor = [0.2, 0.0, 0.8]
resolution = 1e-5
source = { kind = "sphere", center = [3.75, 3.65, 0.7], radius = 0.22 }
'''
FILES = {
    "nan_mass.urdf": urdf('<mass value="1.0"/>', '<mass value="nan"/>'),
    "nan_inertia.urdf": urdf('ixx="0.05"', 'ixx="nan"'),
    "neg_mass.urdf": urdf('<mass value="1.0"/>', '<mass value="-1.0"/>'),
    "text_mass.urdf": urdf('<mass value="1.0"/>', '<mass value="heavy"/>'),
    "neg_inertia.urdf": urdf(L3, L3.replace('izz="0.02"', 'izz="-0.5"')),
    "massless.urdf": urdf(L3, '<mass value="0"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'),
    "dup_joint.urdf": urdf('<joint name="theta3"', '<joint name="theta2"'),
    "dup_link.urdf": urdf('<link name="A">', '<link name="caster"/>\n  <link name="A">'),
    "loop.urdf": urdf("</robot>", '<joint name="loop" type="fixed"><parent link="link1"/><child link="link3"/></joint></robot>'),
    "missing_link.urdf": urdf('<child link="A"/>', '<child link="nowhere"/>'),
    "chain.urdf": chain(3000),
    "malformed.urdf": URDF[: len(URDF) // 2],
    "not_robot.urdf": "<model/>",
    "good.toml": GOOD,
    "scan_source_string.toml": GOOD + '[[obstacles]]\nkind = "scan"\nsource = "sphere"\nsensor = [0, 0, 1]\n',
    "name_table.toml": GOOD.replace('name = "s"', 'name = { a = 1 }'),
    "name_long.toml": GOOD.replace('name = "s"', 'name = "' + "n" * 1000 + '"'),
    "joints_twice.toml": GOOD.replace("theta_deg = [0.0, 60.0, 120.0]", "joints = { theta1 = 0.1 }\njoints_deg = { theta1 = 5.0 }", 1),
    "scan.toml": SCAN,
    "huge_int.json": '{"start": {"x": 0, "y": 0, "phi_deg": 0, "theta_deg": [0, 60, 120]}, '
                     '"goal": {"x": 5, "y": 4, "phi_deg": 30, "theta_deg": [60, 10, 20]}, "duration": 1' + "0" * 400 + "}",
    "digits.json": '{"duration": ' + "1" * 5000 + "}",
    "deep.json": "[" * 200000 + "]" * 200000,
    "bad.toml": "duration = = 3",
    "unknown.toml": GOOD + "speed = 3\n",
    "dup_names.toml": GOOD + '[[obstacles]]\nkind = "sphere"\nname = "b"\ncenter = [2, 2, 0.5]\nradius = 0.2\n[[obstacles]]\nkind = "sphere"\nname = "b"\ncenter = [3, 2, 0.5]\nradius = 0.2\n',
    "goal_in_obstacle.toml": GOOD + '[[obstacles]]\nkind = "cylinder"\nname = "pillar"\ncenter = [5.0, 4.0, 0.5]\nradius = 0.6\nheight = 1.0\n',
    "start_in_obstacle.toml": GOOD + '[[obstacles]]\nkind = "cylinder"\nname = "pillar"\ncenter = [0.0, 0.0, 0.5]\nradius = 0.6\nheight = 1.0\n',
    "neg_radius.toml": GOOD + '[[obstacles]]\nkind = "sphere"\ncenter = [2, 2, 0.5]\nradius = -0.2\n',
    "bad_kind.toml": GOOD + '[[obstacles]]\nkind = "cone"\ncenter = [2, 2, 0.5]\n',
    "short_theta.toml": GOOD.replace("theta_deg = [0.0, 60.0, 120.0]", "theta_deg = [0.0, 60.0]"),
    "neg_kp.toml": GOOD + "[gains]\nkp = -1.0\n",
    "bad_param.toml": GOOD + "[params]\nl2 = -0.45\n",
    "a_file": "x",
    # issue 38: one model, limits that are limits, shapes with sizes
    "planar.urdf": urdf('<joint name="theta3" type="revolute">', '<joint name="theta3" type="planar">'),
    "floating.urdf": urdf('<joint name="theta3" type="revolute">', '<joint name="theta3" type="floating">'),
    "spherical.urdf": urdf('<joint name="theta3" type="revolute">', '<joint name="theta3" type="ball">'),
    "mimic_missing.urdf": urdf('<joint name="theta3" type="revolute">', '<joint name="theta3" type="revolute"><mimic joint="nope"/>'),
    "inverted_limits.urdf": urdf('lower="-6.283185307179586" upper="6.283185307179586" velocity="10"/>\n  </joint>\n  <!-- Link 3',
                                 'lower="1.0" upper="-1.0" velocity="10"/>\n  </joint>\n  <!-- Link 3'),
    "text_limit.urdf": urdf('<limit effort="200" lower="-6.283185307179586"', '<limit effort="strong" lower="-6.283185307179586"'),
    "neg_velocity.urdf": urdf('<limit effort="60" velocity="30"/>', '<limit effort="60" velocity="-30"/>'),
    "neg_wheel.urdf": URDF.replace('<cylinder length="0.04000000000000001" radius="0.1"/>',
                                   '<cylinder length="0.04000000000000001" radius="-0.1"/>'),
    "flat_box.urdf": urdf('<box size="0.62 0.43999999999999995 0.06"/>', '<box size="0.62 0 0.06"/>'),
    "kp_huge.toml": GOOD + "[gains]\nkp = 1e300\n",
    "k0_huge.toml": GOOD + "[gains]\nk0 = 1e300\n",
    "start_huge.toml": GOOD.replace("x = 0.0", "x = 1e300", 1),
    "center_huge.toml": GOOD + '[[obstacles]]\nkind = "sphere"\ncenter = [2e6, 0, 0]\nradius = 0.2\n',
    "obstacles_string.toml": 'obstacles = "pillar"\n' + GOOD,
    "gains_list.toml": 'gains = [1, 2]\n' + GOOD,
    "robot_string.toml": 'robot = 3\n' + GOOD,
    "many.json": '{"obstacles": [' + ", ".join(['{"kind": "sphere", "center": [9, 9, 0.5], "radius": 0.1}'] * 10001) + "]}",
    "wheel_radius_zero.toml": GOOD + '[robot]\nname = "paper"\nwheel_radius = 0.0\n',
    "quote.urdf": URDF.replace('"theta2"', '"the\'ta2"').replace('"right_wheel_joint"', '"right\'wheel"'),
}
