"""Every script of examples/ runs as a user runs it, and the README shows each one as it is."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
#: what each example must print (its own result, not a number it computed itself)
EXPECTED = {
    "batch.py": r"\d+ of 16 converged in [\d.]+ s",
    "custom_shape.py": r"converged at t = [\d.]+ s, .* on the compiled engine\nclosest approach to the ramp: 0\.\d+ m",
    "custom_urdf.py": r"MobileManipulator\('mobman', nq=6, nv=5",
    "named_robot_dynamics.py": r"TIAGo at rest, no torque: \|v'\| = 9\.81",  # free fall of the whole robot: g
    "paper_scenario.py": r"converged at t = 19\.592 s, .* on the compiled engine",
    "pose_task.py": r"converged at t = [\d.]+ s, .* on the compiled engine\ngripper orientation error: \d\.\de-0[3-9] rad",
    "sweep.py": r"4 runs in [\d.]+ s into ",
}


def test_every_example_is_checked():
    assert [p.name for p in EXAMPLES] == sorted(EXPECTED)


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(path, tmp_path):
    if path.name in ("named_robot_dynamics.py", "pose_task.py"):
        pytest.importorskip("example_robot_data")
    done = subprocess.run([sys.executable, str(path)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    assert re.search(EXPECTED[path.name], done.stdout), done.stdout


def _example_blocks(page: Path) -> list[tuple[str, str]]:
    return re.findall(r"```python\n# examples/(\w+\.py)\n(.*?)```", page.read_text(), flags=re.S)


def test_the_readme_and_the_docs_show_the_examples_as_they_are():
    """Each page's snippet of examples/ is the file itself; the README shows at least three, and every example is shown."""
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    shown = {page.name: _example_blocks(page) for page in pages}
    assert len(shown["README.md"]) >= 3
    for page, blocks in shown.items():
        for name, body in blocks:
            assert body.strip() == (ROOT / "examples" / name).read_text().strip(), (page, name)
    assert sorted({name for blocks in shown.values() for name, _ in blocks}) == sorted(p.name for p in (ROOT / "examples").glob("*.py"))
