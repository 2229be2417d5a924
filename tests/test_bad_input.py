"""The bad-input battery (issue 21): every case is refused with exit status 2, one exact error line, no traceback.

The command lines run in this process (``main(argv)``); the files they name are written by the ``files``
fixture (``tests/bad_inputs.py``). ``{d}`` in a case is that folder and ``{paper}`` the paper robot's URDF.
The API's cases are at the end: the exception type and its exact message.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from bad_inputs import FILES

from mobman_pin import (
    DescriptionError,
    InputError,
    MobileManipulator,
    ParameterError,
    ScannedObstacle,
    ScenarioError,
    Sphere,
    paper_scenario,
    run_scenario,
    simulate,
)
from mobman_pin import run as run_cli
from mobman_pin.control import ControlOutput
from mobman_pin.dynamics.description import default_urdf_path
from mobman_pin.scenario import scenario_from_dict, shipped_scenario
from mobman_pin.sweep import __main__ as sweep_cli
from mobman_pin.sweep.lock import folder_lock

PAPER = str(default_urdf_path())
TIAGO = str(shipped_scenario("tiago"))

RUN_CASES = [
    (["--duration", "2e5"], "error: duration = 200000 s at dt = 0.001 s is 200000001 recorded steps, 50.7 GiB of records (at most 4 GiB): shorten the run or coarsen dt"),
    (["--duration", "1e12"], "error: duration = 1e+12 s at dt = 0.001 s is 1000000000000001 recorded steps, 2.53e+08 GiB of records (at most 4 GiB): shorten the run or coarsen dt"),
    (["--dt", "1e-12"], "error: duration = 30 s at dt = 1e-12 s is 30000000000001 recorded steps, 7.6e+06 GiB of records (at most 4 GiB): shorten the run or coarsen dt"),
    (["--dt", "0.5", "--duration", "0.3"], "error: dt = 0.5 s is larger than duration = 0.3 s: the run would take no step"),
    (["--dt", "0"], "python -m mobman_pin.run: error: argument --dt: expected a positive number, got '0'"),
    (["--dt", "-1"], "python -m mobman_pin.run: error: argument --dt: expected a positive number, got '-1'"),
    (["--duration", "nan"], "python -m mobman_pin.run: error: argument --duration: expected a positive number, got 'nan'"),
    (["--kv", "abc"], "python -m mobman_pin.run: error: argument --kv: --kv takes a number >= 0 or 'critical', got 'abc'"),
    (["--kv", "-1"], "python -m mobman_pin.run: error: argument --kv: --kv takes a number >= 0 or 'critical', got '-1'"),
    (["--robot", "nope"], "error: --robot nope: neither a named robot ['paper', 'tiago', 'stretch', 'albert'] nor a .urdf or .xacro file"),
    (["--robot", "{d}/missing.urdf"], "error: --robot {d}/missing.urdf: no such file (looked for {d}/missing.urdf)"),
    (["--robot", "{d}/nan_mass.urdf"], "error: {d}/nan_mass.urdf: link 'link3': mass value='nan': expected a finite number"),
    (["--robot", "{d}/nan_inertia.urdf"], "error: {d}/nan_inertia.urdf: link 'link2': inertia ixx='nan': expected a finite number"),
    (["--robot", "{d}/neg_mass.urdf"], "error: {d}/neg_mass.urdf: link 'link3': mass value='-1.0': expected a mass >= 0 [kg]"),
    (["--robot", "{d}/text_mass.urdf"], "error: {d}/text_mass.urdf: link 'link3': mass value='heavy' is not a number"),
    (["--robot", "{d}/neg_inertia.urdf"], "error: {d}/neg_inertia.urdf: the body moved by joint 'theta3' (links ['link3', 'A']) has a negative principal moment of inertia, -0.5 kg m^2 about its centre of mass: the mass matrix is not positive definite; fix those links' <inertia>"),
    (["--robot", "{d}/massless.urdf"], "error: {d}/massless.urdf: joint 'theta3' moves no mass or inertia (its column of the reduced mass matrix is zero): give the links it carries an <inertial>, or lock it (locked_joints=)"),
    (["--robot", "{d}/dup_joint.urdf"], "error: {d}/dup_joint.urdf: two joints are named 'theta2'; joint names must be unique"),
    (["--robot", "{d}/dup_link.urdf"], "error: {d}/dup_link.urdf: two links are named 'caster'; link names must be unique"),
    (["--robot", "{d}/loop.urdf"], "error: {d}/loop.urdf: link 'link3' is the child of two joints, 'theta3' and 'loop': a kinematic loop, which a URDF cannot describe (keep one joint)"),
    (["--robot", "{d}/missing_link.urdf"], "error: {d}/missing_link.urdf: joint 'A_joint' names the child link 'nowhere', which the URDF does not define"),
    (["--robot", "{d}/chain.urdf"], "error: {d}/chain.urdf: 3005 movable joints, more than the 300 a model is built for (Pinocchio's data alone would need about 836 GiB); fix the unused joints in the URDF (type=\"fixed\")"),
    (["--robot", "{d}/malformed.urdf"], "error: {d}/malformed.urdf: field 'robot': malformed URDF file {d}/malformed.urdf: unclosed token: line 114, column 6"),
    (["--robot", "{d}/not_robot.urdf"], "error: {d}/not_robot.urdf: field 'robot': malformed URDF file {d}/not_robot.urdf: the root element is <model>, expected <robot>"),
    (["--robot", "{paper}", "--wheel-joints", "left_wheel_joint", "right_wheel_joint"], "error: {paper}: field 'robot': wheel_joints=['left_wheel_joint', 'right_wheel_joint'] are swapped: 'left_wheel_joint' is on the left of the root link and 'right_wheel_joint' on its right, so the robot would be built facing backwards; pass wheel_joints=['right_wheel_joint', 'left_wheel_joint'] (the right wheel first)"),
    (["--robot", "{paper}", "--wheel-joints", "a", "b"], "error: {paper}: field 'robot': URDF file {paper} has no joint 'a'; its movable joints are ['right_wheel_joint', 'left_wheel_joint', 'theta1', 'theta2', 'theta3']: name the wheels with wheel_joints=(RIGHT, LEFT) (--wheel-joints RIGHT LEFT)"),
    (["--robot", "{paper}", "--ee-frame", "nope"], "error: {paper}: field 'robot': URDF file {paper} has no frame 'nope' for the end effector; its links are ['base_link', 'caster', 'left_wheel', 'right_wheel', 'link1', 'link2', 'link3', 'A']"),
    (["--robot", "{paper}", "--package-dir", "{d}/nowhere"], "error: --package-dir {d}/nowhere: no such folder (expected the folder that holds the URDF's packages)"),
    (["--robot", "{paper}", "--package-dir", "{d}/bad.toml"], "error: --package-dir {d}/bad.toml: is a file, not a folder (expected the folder that holds the URDF's packages)"),
    (["--robot", "{paper}", "--lock", "theta1=9"], "error: {paper}: field 'robot': locked_joints['theta1'] = 9 is outside the joint's range [-6.28319, 6.28319] (rad, from mobman.urdf)"),
    (["--robot", "paper", "--ee-frame", "nope"], "error: --robot paper has its wheel joints and end effector fixed (right_wheel_joint, left_wheel_joint; A): --wheel-joints, --ee-frame, --package-dir, --lock and --free are for a URDF file or another named robot"),
    (["--wheel-joints", "a", "b"], "error: --wheel-joints, --ee-frame, --package-dir, --lock and --free describe a robot: pass it with --robot (or --scenario, whose robot they change)"),
    (["--scenario", "{d}/scan.toml"], "error: {d}/scan.toml: field 'obstacles[0]': scan resolution 1e-05 m would sample 9,554,112,027 points on 'sphere obstacles[0].source' (about 1.42e+03 GiB), more than the 2,000,000 allowed: expected a resolution of at least 0.0007 m"),
    (["--scenario", "{d}/huge_int.json"], "error: {d}/huge_int.json: field 'duration': expected a finite number, got 10000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000"),
    (["--scenario", "{d}/digits.json"], "error: scenario file {d}/digits.json is malformed: Exceeds the limit (4300 digits) for integer string conversion: value has 5000 digits; use sys.set_int_max_str_digits() to increase the limit"),
    (["--scenario", "{d}/deep.json"], "error: scenario file {d}/deep.json is malformed: nested too deeply"),
    (["--scenario", "{d}/bad.toml"], "error: scenario file {d}/bad.toml is malformed: Invalid value (at line 1, column 12)"),
    (["--scenario", "{d}/unknown.toml"], "error: {d}/unknown.toml: field 'goal.speed': unknown field; valid fields are ['x', 'y', 'phi_deg', 'theta_deg', 'joints', 'joints_deg'], got 3"),
    (["--scenario", "{d}/scan_source_string.toml"], "error: {d}/scan_source_string.toml: field 'obstacles[0].source': expected a table: the shape that was scanned, got 'sphere'"),
    (["--scenario", "{d}/name_table.toml"], "error: {d}/name_table.toml: field 'name': expected a string, got {'a': 1}"),
    (["--scenario", "{d}/name_long.toml"], "error: {d}/name_long.toml: field 'name': expected at most 200 characters, got '1000 characters'"),
    (["--scenario", "{d}/joints_twice.toml"], "error: {d}/joints_twice.toml: field 'start.joints_deg.theta1': given in both joints and joints_deg; give it once, got 5.0"),
    (["--out", ""], "python -m mobman_pin.run: error: argument --out: expected a folder to write the outputs to, got ''"),
    (["--scenario", "{d}/dup_names.toml"], "error: {d}/dup_names.toml: field 'obstacles[1].name': the name of obstacles[0] too; obstacle names must be unique, got 'b'"),
    (["--scenario", "{d}/goal_in_obstacle.toml"], "error: the goal is in collision with obstacle 'pillar' (clearance -0.449 m); move the goal or the obstacle"),
    (["--scenario", "{d}/start_in_obstacle.toml"], "error: the start is in collision with obstacle 'pillar' (clearance -0.452 m); move the start or the obstacle"),
    (["--scenario", "{d}/neg_radius.toml"], "error: {d}/neg_radius.toml: field 'obstacles[0].radius': expected a number > 0, got -0.2"),
    (["--scenario", "{d}/bad_kind.toml"], "error: {d}/bad_kind.toml: field 'obstacles[0].kind': expected one of ['sphere', 'box', 'cylinder', 'scan'], got 'cone'"),
    (["--scenario", "{d}/short_theta.toml"], "error: {d}/short_theta.toml: field 'start.theta_deg': expected a list of 3 numbers, got [0.0, 60.0]"),
    (["--scenario", "{d}/neg_kp.toml"], "error: {d}/neg_kp.toml: field 'gains.kp': expected a number > 0, got -1.0"),
    (["--scenario", "{d}/bad_param.toml"], "error: {d}/bad_param.toml: field 'params': parameter l2=-0.45 is invalid: expected a length > 0 [m]"),
    (["--scenario", "{d}/missing.toml"], "error: scenario file not found: {d}/missing.toml"),
    (["--scenario", "{d}/a_file"], "error: scenario file {d}/a_file: unknown format ''; expected .toml or .json"),
    (["--out", "{d}/a_file"], "error: --out {d}/a_file: is a file, not a folder; name a folder to write into"),
    (["--html", "{d}"], "error: --html {d}: is a folder; name the HTML file to write"),
    (["--out", "{d}/o"], "error: --out {d}/o: summary.json exists there as a folder; remove it or choose another --out"),
    (["--engine", "compiled", "--escape", "circulation"], "error: engine 'compiled': the compiled engine has the detour and no escape (pass --escape detour or none); use engine 'pinocchio' (any robot, any law)"),
    (["--law", "nope"], "python -m mobman_pin.run: error: argument --law: invalid choice: 'nope' (choose from 'corrected', 'printed')"),
    # issue 38: one model, limits that are limits, shapes with sizes, numbers within physical ranges
    (["--robot", "{d}/planar.urdf"], "error: {d}/planar.urdf: joint 'theta3' is planar (3 degrees of freedom): each joint above the base is one coordinate here (revolute, continuous or prismatic); make it fixed, or split it into single-axis joints"),
    (["--robot", "{d}/floating.urdf"], "error: {d}/floating.urdf: joint 'theta3' is floating (6 degrees of freedom): each joint above the base is one coordinate here (revolute, continuous or prismatic); make it fixed, or split it into single-axis joints"),
    (["--robot", "{d}/spherical.urdf"], "error: {d}/spherical.urdf: joint 'theta3' has type 'ball': expected one of ['revolute', 'continuous', 'prismatic', 'fixed']"),
    (["--robot", "{d}/mimic_missing.urdf"], "error: {d}/mimic_missing.urdf: joint 'theta3' mimics 'nope', which the URDF does not define"),
    (["--robot", "{d}/inverted_limits.urdf"], "error: {d}/inverted_limits.urdf: joint 'theta2' <limit> lower=1.0 > upper=-1.0: expected lower <= upper [rad]"),
    (["--robot", "{d}/text_limit.urdf"], "error: {d}/text_limit.urdf: joint 'theta1' <limit> effort='strong' is not a number"),
    (["--robot", "{d}/neg_velocity.urdf"], "error: {d}/neg_velocity.urdf: joint 'right_wheel_joint' <limit> velocity=-30: expected a limit >= 0"),
    (["--robot", "{d}/neg_wheel.urdf"], "error: {d}/neg_wheel.urdf: link 'right_wheel' collision <cylinder> radius='-0.1': expected a size > 0 [m]"),
    (["--robot", "{d}/flat_box.urdf"], "error: {d}/flat_box.urdf: link 'base_link' visual <box> size='0.62 0 0.06': expected three sizes > 0 [m]"),
    (["--robot", "tiago", "--ee-frame", "wheel_right_link"], "error: {tiago}: field 'robot': end-effector frame 'wheel_right_link' turns with the wheel joint 'wheel_right_joint': expected a frame that moves with the arm (ee_frame=, --ee-frame)"),
    (["--scenario", "{d}/kp_huge.toml"], "error: {d}/kp_huge.toml: field 'gains.kp': expected a number of magnitude at most 1e+06 (no robot, room or gain is larger), got 1e+300"),
    (["--scenario", "{d}/k0_huge.toml"], "error: {d}/k0_huge.toml: field 'gains.k0': expected a number of magnitude at most 1e+06 (no robot, room or gain is larger), got 1e+300"),
    (["--scenario", "{d}/start_huge.toml"], "error: {d}/start_huge.toml: field 'start.x': expected a number of magnitude at most 1e+06 (no robot, room or gain is larger), got 1e+300"),
    (["--scenario", "{d}/center_huge.toml"], "error: {d}/center_huge.toml: field 'obstacles[0].center[0]': expected a number of magnitude at most 1e+06 (no robot, room or gain is larger), got 2000000.0"),
    (["--scenario", "{d}/obstacles_string.toml"], "error: {d}/obstacles_string.toml: field 'obstacles': expected a list of tables, got 'pillar'"),
    (["--scenario", "{d}/gains_list.toml"], "error: {d}/gains_list.toml: field 'gains': expected a table, got [1, 2]"),
    (["--scenario", "{d}/robot_string.toml"], "error: {d}/robot_string.toml: field 'robot': expected a table, got 3"),
    (["--dt", "1e-310"], "error: dt = 1e-310 s is too small: duration = 30 s would be more than 1e308 steps; coarsen dt"),
    (["--out", "{d}/" + "x" * 300], "error: --out {d}/" + "x" * 300 + ": cannot write there (File name too long)"),
    (["--html", "{d}/" + "x" * 300 + ".html"], "error: --html {d}/" + "x" * 300 + ".html: File name too long"),
    (["--wheel-radius", "-0.1"], "python -m mobman_pin.run: error: argument --wheel-radius: expected a positive number, got '-0.1'"),
    (["--scenario", "{d}/wheel_radius_zero.toml"], "error: {d}/wheel_radius_zero.toml: field 'robot.wheel_radius': expected a number > 0, got 0.0"),
    (["--robot", "{d}/quote.urdf", "--xacro-arg", "R"], "python -m mobman_pin.run: error: argument --xacro-arg: expected NAME=VALUE, got 'R'"),
    (["--robot", "{paper}", "--xacro-arg", "R=0.2"], "error: {paper}: field 'robot.xacro_args': expected only with urdf = a .xacro file, got {'R': '0.2'}"),
    (["--robot", "{d}/missing.xacro"], "error: --robot {d}/missing.xacro: no such file (looked for {d}/missing.xacro)"),
    (["--robot", "{paper}", "--lock", "theta1=0.1", "--free", "theta1"], "error: --lock and --free both name 'theta1': lock it at a value or free it, not both"),
    (["--free", "j"] * 1001, "python -m mobman_pin.run: error: 2005 arguments, more than the 2000 it takes: put the joints and options in a scenario file (--scenario)"),
    (["--robot", "{d}/quote.urdf", "--wheel-joints", "right'wheel", "left_wheel_joint", "--free", "nope"], "error: {d}/quote.urdf: field 'robot': free_joints names 'nope', which is not a movable joint of {d}/quote.urdf"),
    (["--scenario", "{d}/many.json"], "error: {d}/many.json: field 'obstacles': expected at most 10000 obstacles (merge small ones into fewer shapes), got '10001 obstacles'"),
]

SWEEP_CASES = [
    (["--densities", "3"], "error: scene density=3.0 is out of range: expected a number in [0, 2]"),
    (["--vary", "kd=1,2"], "error: unknown variant field 'kd': expected one of ['repulsion', 'kp', 'kv', 'k0', 'rho0', 'limits', 'escape', 'law', 'goal_scaling', 'planner']"),
    (["--scenes", "0"], "error: scenes=0: expected an integer in [1, 100000] (every scene is drawn before the first run)"),
    (["--vary", "kv=1,2", "--set", "kv=3"], "error: variant field 'kv' is both swept (--vary) and held (--set)"),
    (["--backend", "pool", "--scheduler", "tcp://127.0.0.1:9"], "error: a scheduler address needs backend 'dask'"),
    (["--workers", "0"], "error: workers=0: expected an integer >= 1"),
    (["--workers", "1000000"], "error: workers=1000000: expected at most {most} on this machine (4 per core; a Dask cluster's scheduler= takes more)"),
    (["--scenes", "10000000"], "error: scenes=10000000: expected an integer in [1, 100000] (every scene is drawn before the first run)"),
    (["--seed", str(2**63)], "error: seed=9223372036854775808: expected at most 2**63 - scenes = 9223372036854775608 (the scenes' seeds are 64-bit integers)"),
    (["--batch", "0"], "error: batch=0: expected an integer >= 1"),
    (["--out", "{d}/a_file"], "error: the output '{d}/a_file' is a file, not a folder"),
    (["--kinds", "cone"], "error: scene kinds=['cone']: expected a non-empty list from ['pillar', 'box', 'ball']"),
    (["--robot", "nope"], "error: scene robot='nope': expected a named robot, one of ['albert', 'paper', 'stretch', 'tiago'], a scenario file (.toml, .json) or a URDF or xacro file"),
    (["--robot", "{d}/missing.urdf"], "error: --robot {d}/missing.urdf: no such file (looked for {d}/missing.urdf)"),
    (["--robot", "tiago", "--ee-frame", "arm_tool_link"], "error: --wheel-joints, --ee-frame, --wheel-radius, --xacro-arg, --package-dir, --lock and --free describe a robot given as a URDF or xacro file; for --robot tiago, put them in a scenario file's [robot] table (--robot FILE.toml)"),
    (["--robot", "{d}/good.toml", "--lock", "theta1=0.1"], "error: --wheel-joints, --ee-frame, --wheel-radius, --xacro-arg, --package-dir, --lock and --free describe a robot given as a URDF or xacro file; for --robot {d}/good.toml, put them in its [robot] table"),
    (["--scenes", "abc"], "python -m mobman_pin.sweep: error: argument --scenes: invalid int value: 'abc'"),
    (["--densities", "a,b"], "python -m mobman_pin.sweep: error: argument --densities: expected numbers separated by commas, got 'a,b'"),
    (["--duration", "-1"], "error: scene duration=-1.0 is out of range: expected a number in [0.001, 3600]"),
    (["--dt", "0"], "error: scene dt=0.0 is out of range: expected a number in [1e-05, 0.05]"),
    (["--scanned", "2"], "error: scene scanned=2.0 is out of range: expected a number in [0, 1]"),
    (["--out", "{d}/locked"], "error: another sweep (pid {pid} on this host) is writing into '{d}/locked'; wait for it to end, or choose another --out"),
    (["--vary", "kp=a,b"], "error: variant kp='a': expected a number"),
    (["--set", "kp=1,2"], "error: --set kp: expected one value, got [1.0, 2.0]"),
    (["--seed", "-1"], "error: seed=-1: expected an integer >= 0"),
    (["--vary", "kp=a"] * 1001, "python -m mobman_pin.sweep: error: 2005 arguments, more than the 2000 it takes: put the joints and options in a scenario file (--scenario)"),
    (["--vary", "kp=inf"], "error: variant kp=inf: expected a number > 0 and at most 1e+06"),
    (["--vary", "kv=1e300"], "error: variant kv=1e+300: expected a number >= 0 and at most 1e+06, or 'critical'"),
    (["--out", "{d}/list_json", "--scenes", "2"], "error: {d}/list_json/sweep.json is not a sweep definition (a JSON list, not an object); pass overwrite (--overwrite) to start afresh"),
    (["--out", "{d}/lock_folder", "--scenes", "2"], "error: '{d}/lock_folder/.lock' is a folder, not a lock file; remove it (a sweep writes its lock there)"),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    for name, text in FILES.items():
        (d / name).write_text(text)
    (d / "o" / "summary.json").mkdir(parents=True)
    (d / "list_json").mkdir()
    (d / "list_json" / "sweep.json").write_text("[]")
    (d / "lock_folder" / ".lock").mkdir(parents=True)
    with folder_lock(d / "locked"):  # held by this process, which is alive, for the module's cases
        yield d


def _refused(main, argv, d, capsys) -> str:
    argv = [a.replace("{d}", str(d)).replace("{paper}", PAPER) for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(d / "x")]
    try:
        code = main([*argv, "--quiet"])
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert code == 2, err
    return err.strip().splitlines()[-1].replace(str(d), "{d}").replace(PAPER, "{paper}").replace(f"pid {os.getpid()} ", "pid {pid} ").replace(TIAGO, "{tiago}")


#: (command, argv, line): both commands' cases, named "run: ..." and "sweep: ..."
COMMAND_CASES = [(run_cli.main, a, line) for a, line in RUN_CASES] + [(sweep_cli.main, a, line) for a, line in SWEEP_CASES]
COMMAND_IDS = [f"{cmd}: " + " ".join(a).replace("{d}/", "") for cmd, cases in (("run", RUN_CASES), ("sweep", SWEEP_CASES)) for a, _ in cases]


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize(("main", "argv", "line"), COMMAND_CASES, ids=COMMAND_IDS)
def test_the_commands_refuse(main, argv, line, files, capsys):
    assert _refused(main, argv, files, capsys) == line.replace("{most}", str(4 * (os.cpu_count() or 1)))


# ---------------------------------------------------------------- the API
def _never(q, v):
    return np.zeros(5)


def _wrong_tau(q, v):
    return ControlOutput(np.zeros(3), np.zeros(5), np.zeros(5), np.zeros(0), 1.0, 0.0)


_SCENE = {"start": {"x": 0, "y": 0, "phi_deg": 0}, "goal": {"x": 2, "y": 0, "phi_deg": 0}}


API_CASES = [
    ("from_urdf(None)", lambda r: MobileManipulator.from_urdf(None), InputError,
     "path must be the path of a URDF file (str or os.PathLike), got NoneType None"),
    ("look_ahead='a'", lambda r: MobileManipulator.from_urdf(PAPER, look_ahead="a"), InputError,
     "look_ahead must be a number [m] (the base point's distance ahead of P), got 'a'"),
    ("gravity=nan", lambda r: MobileManipulator.from_urdf(PAPER, gravity=float("nan")), ParameterError,
     "gravity=nan: expected a finite number [m/s^2] (its magnitude, along -z)"),
    ("one wheel", lambda r: MobileManipulator.from_urdf(PAPER, wheel_joints=("right_wheel_joint",)), DescriptionError,
     "wheel_joints must name the right and the left wheel joint, got ['right_wheel_joint']"),
    ("a missing URDF", lambda r: MobileManipulator.from_urdf("nowhere.urdf"), DescriptionError, "URDF file not found: nowhere.urdf"),
    ("run_scenario('paper')", lambda r: run_scenario("paper"), InputError,
     "scenario must be a Scenario (paper_scenario(), load_scenario(path)), got str 'paper'"),
    ("dt=-1", lambda r: run_scenario(paper_scenario().replace(dt=-1.0)), InputError, "dt must be a positive finite number, got -1.0"),
    ("duration=1e9", lambda r: run_scenario(paper_scenario().replace(duration=1e9)), InputError,
     "duration = 1e+09 s at dt = 0.001 s is 1000000000001 recorded steps, 2.53e+05 GiB of records (at most 4 GiB): shorten the run or coarsen dt"),
    ("controller=42", lambda r: simulate(r, 42, np.zeros(6), duration=0.01), InputError,
     "controller must be None or callable as controller(q, v) -> ControlOutput, got int"),
    ("a controller returning an array", lambda r: simulate(r, _never, np.zeros(6), duration=0.01), InputError,
     "the controller returned a ndarray: expected a ControlOutput (tau, X, Xdot, clearance, sigma_min, damping)"),
    ("a controller returning tau of the wrong shape", lambda r: simulate(r, _wrong_tau, np.zeros(6), duration=0.01), InputError,
     "the controller returned tau of shape (3,): expected (5,) (wheels first, then the joints)"),
    ("free_joints not a list", lambda r: scenario_from_dict({**_SCENE, "robot": {"urdf": PAPER, "free_joints": "theta2"}}),
     ScenarioError, "scenario: field 'robot.free_joints': expected a list of joint names, got 'theta2'"),
    ("package_dirs not a list", lambda r: scenario_from_dict({**_SCENE, "robot": {"urdf": PAPER, "package_dirs": 3}}),
     ScenarioError, "scenario: field 'robot.package_dirs': expected a list of folders, got 3"),
    ("v0=1e200", lambda r: simulate(r, None, np.zeros(6), np.full(5, 1e200), duration=0.01), InputError,
     "v0 has |v| = 1e+200 [rad/s or m/s], above the blow-up limit stop.max_speed=10000: the run would stop as diverged at t = 0"),
    ("scan resolution 1e-5", lambda r: ScannedObstacle(Sphere(center=[3.75, 3.65, 0.7], radius=0.22, name="ball"), [0.2, 0, 0.8], resolution=1e-5),
     ScenarioError, "scan resolution 1e-05 m would sample 9,554,112,027 points on 'ball' (about 1.42e+03 GiB), more than the 2,000,000 "
     "allowed: expected a resolution of at least 0.0007 m"),
    ("duplicate obstacle names", lambda r: paper_scenario().replace(obstacles=(Sphere(center=[2, 2, 0.5], radius=0.2, name="b"),
                                                                               Sphere(center=[3, 2, 0.5], radius=0.2, name="b"))),
     ScenarioError, "obstacles[1] has the name of obstacles[0], 'b': obstacle names must be unique"),
]  # fmt: skip


@pytest.mark.parametrize(("call", "kind", "message"), [c[1:] for c in API_CASES], ids=[c[0] for c in API_CASES])
def test_api_refuses(call, kind, message, robot):
    with pytest.raises(kind) as err:
        call(robot)
    assert str(err.value) == message


def test_the_battery_is_large():
    assert len(RUN_CASES) + len(SWEEP_CASES) + len(API_CASES) >= 60
