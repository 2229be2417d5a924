"""The main job, end to end: python -m mobman_pin.run."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mobman_pin import run as cli


def _refuse(token: str) -> float:
    raise ValueError(f"{token} is not JSON")


def read_json(text: str):
    """A strict JSON parser: NaN, Infinity and -Infinity are refused (RFC 8259)."""
    return json.loads(text, parse_constant=_refuse)


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    code = cli.main(["--out", str(out), "--quiet"])
    return code, out


def test_default_run_meets_the_done_criteria(default_run):
    code, out = default_run
    assert code == 0
    s = read_json((out / "summary.json").read_text())
    assert s["converged"] is True and s["status"] == "converged"
    assert s["final_task_error"] < 0.01
    assert all(c > 0 for c in s["min_clearance"].values()) and len(s["min_clearance"]) == 2
    assert 0 < s["max_lateral_slip"] <= 1e-3  # m/s; 2.1e-4 at the repulsion peaks
    assert s["lateral_drift"] <= 1e-4  # m over the run (1.6e-5 measured)
    assert abs(s["energy_balance"]) <= 1e-3  # J, against |work| of a few J (4.9e-5 measured)
    assert s["all_finite"] is True
    for key in ("max_abs_torque", "min_singular_value", "sim_time_s", "wall_time_s"):
        assert key in s
    for name in ("fig2_wheel_torques.png", "fig3_link_torques.png", "top_view.png", "task_error_clearance.png"):
        assert (out / name).stat().st_size > 10_000


def test_trajectory_file(default_run):
    _, out = default_run
    data = np.load(out / "trajectory.npz")
    n = len(data["t"])
    assert data["q"].shape == (n, 6) and data["v"].shape == (n, 5) and data["tau"].shape == (n, 5) and data["X"].shape == (n, 5)
    np.testing.assert_allclose(np.diff(data["t"]), 1e-3)


def test_failed_run_exits_nonzero_and_saves(tmp_path):
    scenario = tmp_path / "s.json"
    scenario.write_text(json.dumps({
        "duration": 5.0,
        "start": {"x": 0, "y": 0, "phi_deg": 0, "theta_deg": [0, 60, 120]},
        "goal": {"x": 4, "y": 0, "phi_deg": 0, "theta_deg": [0, 60, 120]},
        "gains": {"k0": 0.0},
        "planner": "field",  # the paper's field, without repulsion, drives into the wall (the guided planner goes round it)
        "obstacles": [{"kind": "box", "name": "wall", "center": [1.6, 0, 0.4], "size": [0.2, 3, 1]}],
    }))  # fmt: skip
    code = cli.main(["--scenario", str(scenario), "--out", str(tmp_path / "o"), "--quiet"])
    assert code == 1
    s = read_json((tmp_path / "o" / "summary.json").read_text())
    assert s["status"] == "collision" and s["steps"] > 100
    assert (tmp_path / "o" / "trajectory.npz").exists()


def test_bad_command_lines(tmp_path, capsys):
    assert cli.main(["--scenario", str(tmp_path / "none.toml"), "--out", str(tmp_path)]) == 2
    assert "error: scenario file not found" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["--kv", "fast"])
    assert "--kv takes a number >= 0 or 'critical', got 'fast'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["--law", "exact"])
    with pytest.raises(SystemExit):
        cli.main(["--dt", "-1"])


def test_module_entry_point_help():
    out = subprocess.run([sys.executable, "-m", "mobman_pin.run", "--help"], capture_output=True, text=True, check=True)
    for option in ("--duration", "--dt", "--kv", "--law", "--repulsion", "--no-obstacles", "--scenario", "--out", "--quiet"):
        assert option in out.stdout


def test_core_never_imports_the_viewer():
    code = "import sys, mobman_pin, mobman_pin.run, mobman_pin.pipeline; assert 'meshcat' not in sys.modules; print('ok')"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "ok", out.stderr


def test_unwritable_out_fails_before_simulating(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    start = __import__("time").perf_counter()
    code = cli.main(["--out", str(blocker / "sub"), "--quiet"])
    assert code == 2 and __import__("time").perf_counter() - start < 5.0  # nothing was simulated
    err = capsys.readouterr().err
    assert err.startswith(f"error: --out {blocker / 'sub'}: cannot write there (")


def test_every_failure_says_why(capsys, tmp_path):
    code = cli.main(["--out", str(tmp_path), "--quiet", "--duration", "0.2"])
    assert code == 1
    assert capsys.readouterr().err.strip() == "error: the run did not converge: ran the full 0.2 s (status finished)"


def test_help_documents_exit_codes_and_defaults(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    out = capsys.readouterr().out
    assert "exit status:\n  0  the run converged without collision" in out
    flat = " ".join(out.split())  # argparse wraps the help text
    assert "(default: the scenario's; whole-body for the paper's)" in flat and "(default corrected)" in flat
    assert "(default: obey the URDF's)" in flat and "(default: the scenario's, detour)" in flat


def test_default_run_reports_robot_joints_and_limits(default_run):
    _, out = default_run
    s = read_json((out / "summary.json").read_text())
    assert s["robot"] == "paper" and s["joint_names"] == ["theta1", "theta2", "theta3"]
    assert s["limits_enforced"] is True and s["tasks"] == ["A.x", "A.y", "A.z", "L.x", "L.y"]
    assert s["planner"] == "guided" and s["escape"] == "none" and s["route"]["tier"] == 1  # the guide is the escape
    assert s["meshes"] == "pieces"
    assert s["tasks_converged"] is True and s["configuration_reached"] is True
    assert s["effort_limit"] == [60.0, 60.0, 200.0, 200.0, 200.0]  # the URDF's (urdf/mobman.urdf.xacro)
    assert max(s["limits"]["max_torque_ratio"].values()) <= 1.0


def test_no_limits_no_escape_is_todays_run(tmp_path):
    code = cli.main(["--out", str(tmp_path), "--quiet", "--planner", "field", "--no-limits", "--escape", "none", "--meshes", "hull"])
    s = read_json((tmp_path / "summary.json").read_text())
    assert code == 0 and s["message"].startswith("converged at t = 10.558 s") and s["engine"] == "compiled" and s["meshes"] == "hull"
    assert s["limits_enforced"] is False and s["limits"]["max_torque_ratio"]["theta2"] > 6.0


def test_robot_option_runs_the_shipped_scenario(tmp_path, capsys):
    pytest.importorskip("example_robot_data")
    code = cli.main(["--robot", "tiago", "--out", str(tmp_path), "--quiet", "--duration", "0.3"])
    assert code == 1  # 0.3 s is not enough to arrive
    s = read_json((tmp_path / "summary.json").read_text())
    assert s["robot"] == "tiago" and s["scenario"] == "TIAGo: around a crate, torso up"
    assert s["joint_names"][:2] == ["torso_lift_joint", "arm_1_joint"] and len(s["tau_names"]) == 12
    err = capsys.readouterr().err
    assert err.startswith("warning: ") and "unphysical inertia" in err  # TIAGo's antenna links, one line each


@pytest.mark.parametrize(
    "args, message",
    [
        (["--robot", "tiago", "--engine", "compiled", "--escape", "circulation"],
         "error: engine 'compiled': the compiled engine has the detour and no escape (pass --escape detour or none); use engine 'pinocchio' (any robot, any law)"),
        (["--robot", "nowhere.urdf"], "error: --robot nowhere.urdf: no such file (looked for {cwd}/nowhere.urdf)"),
        (["--robot", "r2d2"], "error: --robot r2d2: neither a named robot ['paper', 'tiago', 'stretch', 'albert'] nor a .urdf or .xacro file"),
        (["--ee-frame", "A"], "error: --wheel-joints, --ee-frame, --package-dir, --lock and --free describe a robot: pass it with --robot (or --scenario, whose robot they change)"),
        (["--robot", "paper", "--ee-frame", "nope"],
         "error: --robot paper has its wheel joints and end effector fixed (right_wheel_joint, left_wheel_joint; A): "
         "--wheel-joints, --ee-frame, --package-dir, --lock and --free are for a URDF file or another named robot"),
        (["--engine", "compiled", "--escape", "circulation"],
         "error: engine 'compiled': the compiled engine has the detour and no escape (pass --escape detour or none); use engine 'pinocchio' (any robot, any law)"),
    ],
)  # fmt: skip
def test_robot_and_engine_errors(args, message, tmp_path, capsys):
    assert cli.main([*args, "--out", str(tmp_path), "--quiet"]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == message.format(cwd=Path.cwd().resolve())


def test_any_urdf_with_its_wheels_and_end_effector(tmp_path):
    """--robot FILE.urdf: the packaged paper URDF, named by hand, drives 2 m ahead."""
    from mobman_pin.dynamics.description import default_urdf_path

    code = cli.main(["--robot", str(default_urdf_path()), "--wheel-joints", "right_wheel_joint", "left_wheel_joint",
                     "--ee-frame", "A", "--out", str(tmp_path), "--quiet", "--duration", "0.2"])  # fmt: skip
    s = read_json((tmp_path / "summary.json").read_text())
    assert code == 1 and s["scenario"] == "mobman: 2 m ahead" and s["joint_names"] == ["theta1", "theta2", "theta3"]


@pytest.mark.parametrize("debug", [False, True])
def test_an_internal_error_exits_3_with_an_error_line(debug, tmp_path, capsys, monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(cli, "run_scenario", boom)
    code = cli.main(["--out", str(tmp_path), "--quiet", *(["--debug"] if debug else [])])
    err = capsys.readouterr().err
    assert code == 3
    if debug:
        assert "Traceback (most recent call last)" in err and err.strip().splitlines()[-1] == "error: internal error: RuntimeError: boom"
    else:
        assert "Traceback" not in err
        assert err.strip().splitlines()[-1] == "error: internal error: RuntimeError: boom (--debug prints the traceback)"


@pytest.mark.parametrize(
    "args, message",
    [
        # (10**15 + 1) rows of 34 floats (t, q 6, v, tau, tau* 5 each, X 5, 2 clearances, 5 scalars): 2.72e17 B = 2.53e8 GiB
        (["--duration", "1e12"], "error: duration = 1e+12 s at dt = 0.001 s is 1000000000000001 recorded steps, 2.53e+08 GiB of "
                                 "records (at most 4 GiB): shorten the run or coarsen dt"),
        (["--duration", "0.0004"], "error: dt = 0.001 s is larger than duration = 0.0004 s: the run would take no step"),
    ],
)  # fmt: skip
def test_run_lengths_are_bounded_before_anything_runs(args, message, tmp_path, capsys):
    assert cli.main([*args, "--out", str(tmp_path), "--quiet"]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == message
    assert not (tmp_path / "summary.json").exists()


def test_output_paths_are_checked_before_simulating(tmp_path, capsys):
    (tmp_path / "o" / "summary.json").mkdir(parents=True)
    assert cli.main(["--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"error: --out {tmp_path / 'o'}: summary.json exists there as a folder; remove it or choose another --out"
    )
    (tmp_path / "page").mkdir()
    assert cli.main(["--out", str(tmp_path / "p"), "--quiet", "--html", str(tmp_path / "page")]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == f"error: --html {tmp_path / 'page'}: is a folder; name the HTML file to write"
    assert not (tmp_path / "p" / "trajectory.npz").exists()  # nothing was simulated


def test_repulsion_option_reaches_the_run(tmp_path):
    """--repulsion changes the law that runs (the summary names it), set once on the scenario."""
    assert cli.main(["--out", str(tmp_path), "--quiet", "--duration", "0.2", "--repulsion", "inertial"]) in (0, 1)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["repulsion"] == "inertial"


def test_a_relative_robot_path_is_relative_to_where_the_user_stands(tmp_path):
    """--robot sub/robot.urdf from the folder above it: the file is found (it was looked for under sub/sub/)."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    (tmp_path / "sub").mkdir()
    shutil.copy(Path(__file__).resolve().parent.parent / "urdf" / "mobman.urdf", tmp_path / "sub" / "robot.urdf")
    run = subprocess.run([sys.executable, "-m", "mobman_pin.run", "--robot", "sub/robot.urdf", "--ee-frame", "A", "--duration", "0.05",
                          "--out", "out"], cwd=tmp_path, capture_output=True, text=True, timeout=600)  # fmt: skip
    assert "no such file" not in run.stderr, run.stderr
    assert run.returncode == 1 and (tmp_path / "out" / "summary.json").is_file(), run.stderr[-1000:]  # ran its 0.05 s, not converged


def test_a_clipped_torque_plot_says_its_peak_as_it_is():
    """TurtleBot3's wheels peaked at 0.26 N m and the caption read 0 N m."""
    from mobman_pin.plots import clip_caption

    assert clip_caption(0.2604) == "clipped: peak |tau| = 0.26 N m"
    assert clip_caption(1234.5) == "clipped: peak |tau| = 1.23e+03 N m"


def test_robot_options_merge_into_a_scenarios_robot(tmp_path):
    """--scenario with --lock and --free: the file's robot keeps its own fields (wheel_effort), the options win where both say."""
    from mobman_pin.dynamics.description import default_urdf_path

    toml = tmp_path / "s.toml"
    toml.write_text(f'[robot]\nurdf = "{default_urdf_path()}"\nee_frame = "A"\nwheel_effort = 7.5\nlocked_joints = {{ theta1 = 0.2 }}\n'
                    '[start]\nx = 0.0\ny = 0.0\nphi_deg = 0.0\n[goal]\nx = 1.0\ny = 0.0\nphi_deg = 0.0\n')  # fmt: skip
    ns = cli.parser().parse_args(["--scenario", str(toml), "--lock", "theta3=0.5", "--lock", "theta1=0.1"])
    sc = cli._scenario(ns)
    assert sc.robot_options["locked_joints"] == {"theta1": 0.1, "theta3": 0.5} and sc.robot_options["wheel_effort"] == 7.5
    ns = cli.parser().parse_args(["--scenario", str(toml), "--free", "theta1"])
    assert cli._scenario(ns).robot_options["locked_joints"] == {"theta1": None}  # freed: the file's lock gone, None the reader's "free"


def test_the_top_views_legend_names_few_obstacles_and_counts_many_by_kind():
    """Issue 36: 209 obstacles gave 209 legend entries; past six the legend lists each kind once, with its count."""
    from mobman_pin import Box, Cylinder, Sphere
    from mobman_pin.plots import obstacle_labels

    few = [Sphere(center=[1, 0, 0.5], radius=0.2, name="ball"), Box(center=[2, 0, 0.2], size=(0.4, 0.4, 0.4))]
    assert obstacle_labels(few) == ["ball", "obstacles[1]"]
    many = [Cylinder(center=[k, 1, 0.5], radius=0.1, height=1.0, name=f"c{k}") for k in range(5)]
    many += [Box(center=[k, -1, 0.2], size=(0.3, 0.3, 0.4), name=f"b{k}") for k in range(3)]
    assert obstacle_labels(many) == ["cylinder (5)", None, None, None, None, "box (3)", None, None]


def test_the_clearance_plot_and_the_summary_name_the_nearest_few():
    """Issue 36: with more than five obstacles, the five whose least clearance is smallest, nearest first; NaN is far."""
    from mobman_pin.plots import nearest_obstacles

    least = [0.9, np.nan, 0.2, 0.5, 3.0, 0.1, 0.7, 0.3]
    clearance = np.array([least, [x + 1.0 for x in least]])  # each column's least is its first row
    assert nearest_obstacles(clearance) == [5, 2, 7, 3, 6]
    assert nearest_obstacles(clearance[:, :4]) == [0, 1, 2, 3]  # few: all, in their order
