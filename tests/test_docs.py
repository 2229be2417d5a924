"""The scenario examples of docs/scenario.md and the shipped scenario files load as documented."""

from __future__ import annotations

import re
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

from mobman_pin import ScenarioError
from mobman_pin.scenario import scenario_from_dict, shipped_scenario

DOC = Path(__file__).resolve().parent.parent / "docs" / "scenario.md"
BLOCKS = re.findall(r"```toml\n(.*?)```", DOC.read_text(), flags=re.S)


def test_the_page_has_its_three_examples():
    assert len(BLOCKS) == 3


@pytest.mark.parametrize("index", range(3))
def test_every_example_loads(index):
    pytest.importorskip("example_robot_data")
    data = tomllib.loads(BLOCKS[index])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = scenario_from_dict(data, source=str(DOC))
    assert sc.name == data["name"]
    if index == 0:
        assert sc.params.l2 == 0.45 and len(sc.obstacles) == 2 and sc.duration == 30.0
        np.testing.assert_allclose(np.degrees(sc.q_goal[3:]), [60.0, 10.0, 20.0])
    if index == 1:
        assert sc.robot == "tiago" and sc.repulsion == "inertial"
        assert sc.q_goal[3] == 0.3 and sc.q_goal[4] == pytest.approx(np.radians(30.0))
    if index == 2:
        assert sc.robot.endswith("mobman.urdf") and sc.escape == "none" and sc.planner == "field"
        assert sc.X_goal.tolist() == [1.4, 0.0, 0.6, 1.2, 0.0] and sc.tasks[0].kp == 1.0


@pytest.mark.parametrize("name", ["tiago", "stretch", "albert"])
def test_shipped_files_load(name):
    from mobman_pin.dynamics import robots

    if not robots.available()[name]:
        pytest.skip(f"robot {name!r} is not installed")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = scenario_from_dict(tomllib.loads(shipped_scenario(name).read_text()), source=str(shipped_scenario(name)))
    assert sc.robot == name and sc.obstacles and sc.limits


def test_an_error_from_the_page_is_what_the_loader_says():
    data = tomllib.loads(BLOCKS[0])
    data["goal"]["theta_deg"] = [60.0, 400.0, 20.0]
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(data, source="s.toml")
    assert str(err.value).startswith("s.toml: field 'goal.theta2': outside the joint's range [-6.28319, 6.28319], got 6.98")


def test_the_sweep_page_lists_every_row_column():
    from mobman_pin.sweep.runner import ROW_COLUMNS

    page = (DOC.parent / "sweep.md").read_text()
    listed = re.findall(r"^\| `(\w+)` \|", page, flags=re.M)
    assert listed == list(ROW_COLUMNS)


def test_the_readme_study_table_is_the_study_json():
    """The README's planner table is benchmarks/planner_study.py's rendering of its JSON, not hand-typed numbers."""
    import importlib.util
    import json

    root = DOC.parent.parent
    spec = importlib.util.spec_from_file_location("planner_study", root / "benchmarks" / "planner_study.py")
    study = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(study)
    result = json.loads((root / "benchmarks" / "results" / "planner_study.json").read_text())
    table = study.readme_table(result)
    assert table.count("\n") == len(result["groups"]) + 1 and table in (root / "README.md").read_text()
