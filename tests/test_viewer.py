"""The meshcat export, opened in real headless Chromium; and the viewer without meshcat."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from mobman_pin import DependencyError
from mobman_pin import run as cli
from mobman_pin.pipeline import run_scenario
from mobman_pin.scenario import paper_scenario

meshcat = pytest.importorskip("meshcat", reason="meshcat is not installed (pip install 'mobman-pin[viewer]')")
from mobman_pin import viewer  # noqa: E402


@pytest.fixture(scope="module")
def exported(tmp_path_factory, robot):
    run = run_scenario(paper_scenario().replace(duration=3.0), robot=robot)
    path = tmp_path_factory.mktemp("html") / "run.html"
    size, seconds = viewer.export_html(run, path)
    return run, path, size


def test_export_is_self_contained(exported):
    _, path, size = exported
    text = path.read_text()
    assert size == path.stat().st_size > 500_000  # the viewer script is inlined
    assert "<script src" not in text and "<link" not in text  # nothing fetched from elsewhere
    assert "new MeshCat.Viewer" in text and text.count("data:application/octet-binary;base64,") > 20


def _colour_mask(img: np.ndarray, name: str) -> np.ndarray:
    r, g, b = (img[..., i].astype(int) for i in range(3))
    if name == "platform blue":  # URDF rgba 0.12 0.35 0.85
        return (b > 140) & (b - r > 90) & (b - g > 40)
    if name == "arm orange":  # URDF rgba 1.0 0.45 0.0
        return (r > 190) & (g > 60) & (g < 170) & (b < 70) & (r - g > 60)
    if name == "scan red":  # the scanned part, rgba 0.85 0.1 0.15
        return (r > 120) & (g < 60) & (b < 70)
    raise KeyError(name)


def _shot(path, tmp_path, t):
    from PIL import Image

    png = viewer.screenshot(path, tmp_path / f"t{t}.png", t=t)
    return np.asarray(Image.open(png).convert("RGB"))


@pytest.mark.skipif(viewer.find_chromium() is None, reason="Chromium is not installed (apt-get install chromium)")
def test_chromium_shows_the_robot_moving(exported, tmp_path):
    _, path, _ = exported
    early, late = _shot(path, tmp_path, 0.2), _shot(path, tmp_path, 2.9)
    for img in (early, late):
        assert img.shape[2] >= 3 and img.std() > 10  # not a blank page
        for colour in ("platform blue", "arm orange", "scan red"):
            assert _colour_mask(img, colour).sum() > 50, colour
    # the platform is elsewhere at the two animation times
    blue0, blue1 = (np.argwhere(_colour_mask(img, "platform blue")).mean(axis=0) for img in (early, late))
    assert np.linalg.norm(blue1 - blue0) > 40  # pixels


def test_without_meshcat_the_viewer_fails_with_a_hint(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "meshcat", None)  # makes `import meshcat` raise ImportError
    with pytest.raises(DependencyError, match=r"the viewer needs meshcat: pip install 'mobman-pin\[viewer\]'"):
        viewer.require_meshcat()
    assert cli.main(["--html", str(tmp_path / "x.html"), "--out", str(tmp_path), "--quiet"]) == 2
    assert "the viewer needs meshcat" in capsys.readouterr().err


def test_viewer_cli_reads_its_input_and_never_writes_it(exported, tmp_path, capsys):
    _, path, _ = exported
    before, stamp = path.read_bytes(), path.stat().st_mtime_ns
    missing = tmp_path / "none.html"
    assert viewer.main([str(missing), "--png", str(tmp_path / "a.png")]) == 2
    assert capsys.readouterr().err == (
        f"error: {missing}: no such file; write one with python -m mobman_pin.run --html {missing}\n"
    )
    assert not missing.exists()  # an input is never created
    assert viewer.main([str(path), "--png", str(path)]) == 2
    assert capsys.readouterr().err == f"error: --png {path} is the input animation; choose another file\n"
    assert viewer.main([str(path), "--png", str(tmp_path / "a.png"), "--time", "-1"]) == 2
    assert capsys.readouterr().err == "error: --time -1.0: expected a time >= 0 [s]\n"
    assert viewer.main([str(path), "--png", str(tmp_path / "a.png"), "--size", "10", "750"]) == 2
    assert capsys.readouterr().err == "error: --size 10 750: expected a width and a height in [64, 4096] pixels\n"
    assert path.read_bytes() == before
    if viewer.find_chromium() is not None:
        assert viewer.main([str(path), "--png", str(tmp_path / "a.png"), "--time", "1", "--size", "640", "360"]) == 0
        assert (tmp_path / "a.png").stat().st_size > 10_000
        import matplotlib.image

        assert matplotlib.image.imread(tmp_path / "a.png").shape[:2] == (360, 640)  # the size asked for
        assert path.read_bytes() == before and path.stat().st_mtime_ns == stamp  # read, not re-written


_SLOW_PAGE = """<!DOCTYPE html><html><body style="margin:0; background:white"><script>
window.mobmanReady = false;  // a scene that takes 7 s of real work to build, as a large export does
var until = Date.now() + 7000;
(function build() {
  if (Date.now() < until) { setTimeout(build, 50); return; }
  document.body.style.background = "rgb(255, 0, 0)";
  requestAnimationFrame(function () { requestAnimationFrame(function () { window.mobmanReady = true; }); });
})();
</script></body></html>"""


@pytest.mark.skipif(viewer.find_chromium() is None, reason="Chromium is not installed (apt-get install chromium)")
def test_a_screenshot_waits_for_the_scene_not_for_a_budget(tmp_path):
    """Chromium's --screenshot with a 5 s virtual-time budget shoots this page white; the page is shot once ready."""
    from PIL import Image

    from mobman_pin import browser

    page = tmp_path / "slow.html"
    page.write_text(_SLOW_PAGE)
    png = browser.screenshot(page.as_uri(), tmp_path / "slow.png", (200, 150), timeout=60.0)
    img = np.asarray(Image.open(png).convert("RGB")).astype(int)
    assert img.shape == (150, 200, 3)
    assert (img[..., 0] > 240).all() and (img[..., 1] < 15).all() and (img[..., 2] < 15).all()  # red: built
    never = tmp_path / "never.html"
    never.write_text("<html><script>window.mobmanReady = false;</script></html>")
    with pytest.raises(DependencyError, match=r"^Chromium \(.*\): never\.html was not ready within 3 s$"):
        browser.screenshot(never.as_uri(), tmp_path / "never.png", (200, 150), timeout=3.0, what="never.html")


#: two objects, the first without texture coordinates, the second with them (as Albert's Panda link5.obj)
_TWO_OBJECTS = """o without_uv
v 0 0 0
v 0.1 0 0
v 0 0.1 0
vn 0 0 1
f 1//1 2//1 3//1
o with_uv
v 0 0 0.1
v 0.1 0 0.1
v 0 0.1 0.1
vt 0 0
vt 1 0
vt 0 1
f 4/1/1 5/2/1 6/3/1
"""


@pytest.mark.skipif(viewer.find_chromium() is None, reason="Chromium is not installed (apt-get install chromium)")
def test_an_obj_of_several_objects_is_drawn(tmp_path, recwarn):
    """meshcat's viewer cannot merge OBJ objects whose attributes differ (Albert's Panda link5, link6, hand): rewritten, they are drawn."""
    import warnings

    from mobman_pin import DescriptionWarning
    from mobman_pin.dynamics.description import default_urdf_path

    (tmp_path / "two.obj").write_text(_TWO_OBJECTS)
    text = default_urdf_path().read_text()
    old = '<cylinder length="0.4" radius="0.048"/>'
    assert old in text
    (tmp_path / "robot.urdf").write_text(text.replace(old, '<mesh filename="two.obj"/>', 1))
    sc = paper_scenario().replace(robot=str(tmp_path / "robot.urdf"), duration=0.02, obstacles=())
    run = run_scenario(sc)
    page = tmp_path / "two.html"
    viewer.export_html(run, page)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DescriptionWarning)  # a missing object warns: it must not
        viewer.screenshot(page, tmp_path / "two.png", t=0.0)


def test_the_picture_frames_the_path_the_goal_and_every_obstacle():
    """Issue 37: the floor (and the camera's distance) came from the path alone, with a fixed 1.5 m border."""
    import numpy as np

    from mobman_pin import Sphere, paper_scenario, run_scenario

    far = Sphere(center=[1.0, -6.0, 0.5], radius=0.4, name="far")
    sc = paper_scenario()
    run = run_scenario(sc.replace(duration=0.5, obstacles=(*sc.obstacles, far)))
    lo, hi = viewer.scene_box(run)
    assert np.all(lo <= np.array([1.0 - 0.4, -6.0 - 0.4]) - 0.5) and np.all(hi >= np.asarray(sc.q_goal[:2]) + 0.5)
    assert np.all(lo <= run.result.q[:, :2].min(axis=0)) and np.all(hi >= run.result.q[:, :2].max(axis=0))
