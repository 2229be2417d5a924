"""Issue 38: outputs that never replace an input, written whole or not at all; signals that keep the run; pages
that hold only the robot's own files.

Every case runs the command in this process (``main(argv)``) or, for a real file-size fault, in a child
process; the messages are exact.
"""

from __future__ import annotations

import hashlib
import json
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mobman_pin import OutputError, RunInterrupted, paper_scenario, run_scenario
from mobman_pin import run as run_cli
from mobman_pin.dynamics.description import default_urdf_path
from mobman_pin.outputs import write_file
from mobman_pin.page_inputs import check_textures

SHORT = ["--duration", "0.2", "--engine", "pinocchio", "--quiet"]


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _run(argv, capsys) -> tuple[int, str]:
    code = run_cli.main([str(a) for a in argv])
    return code, capsys.readouterr().err.strip().splitlines()[-1]


# ---------------------------------------------------------------- outputs never replace an input
@pytest.fixture
def done(tmp_path, capsys):
    """A folder with a finished run's outputs in out/ and a scenario file beside it."""
    scenario = tmp_path / "s.toml"
    scenario.write_text('name = "s"\nduration = 0.2\n[start]\nx = 0.0\ny = 0.0\nphi_deg = 0.0\n[goal]\nx = 1.0\ny = 0.0\nphi_deg = 0.0\n')
    run_cli.main([*SHORT, "--out", str(tmp_path / "out")])
    capsys.readouterr()
    return tmp_path


CLASHES = [
    ("out/summary.json", "summary.json, which --out writes too"),
    ("out/../out/trajectory.npz", "trajectory.npz, which --out writes too"),
    ("link.html", "fig2_wheel_torques.png, which --out writes too"),  # a symlink to a figure
    ("hard.html", "top_view.png, which --out writes too"),  # a hard link to a figure
    ("s.toml", "the scenario file (--scenario)"),
]


@pytest.mark.parametrize(("html", "what"), CLASHES, ids=[c[0] for c in CLASHES])
def test_an_output_that_is_an_input_or_another_output_is_refused(done, html, what, capsys):
    (done / "link.html").symlink_to(done / "out" / "fig2_wheel_torques.png")
    os.link(done / "out" / "top_view.png", done / "hard.html")
    before = {p: _digest(p) for p in done.rglob("*") if p.is_file()}
    code, line = _run([*SHORT, "--scenario", done / "s.toml", "--out", done / "out", "--html", done / html], capsys)
    assert (code, line) == (2, f"error: --html {done / html}: is {what}; writing there would replace it: choose another file")
    assert {p: _digest(p) for p in done.rglob("*") if p.is_file()} == before


def test_an_output_that_is_the_urdf_is_refused(tmp_path, capsys):
    urdf = tmp_path / "r.urdf"
    urdf.write_text(default_urdf_path().read_text())
    code, line = _run([*SHORT, "--robot", urdf, "--out", tmp_path / "out", "--html", urdf], capsys)
    assert (code, line) == (2, f"error: --html {urdf}: is the robot's URDF; writing there would replace it: choose another file")
    assert urdf.read_text() == default_urdf_path().read_text()


# ---------------------------------------------------------------- whole or not at all
def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "summary.json"
    target.write_text("old")

    def half(tmp: Path) -> None:
        tmp.write_text("half of the new")
        raise OSError(28, "No space left on device")

    with pytest.raises(OutputError) as err:
        write_file(target, half)
    assert str(err.value) == f"{target}: could not be written: No space left on device"
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def test_a_symlinked_output_is_replaced_not_its_target(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    (tmp_path / "page.html").symlink_to(victim)
    write_file(tmp_path / "page.html", lambda tmp: tmp.write_text("page"))
    assert victim.read_text() == "keep me"
    assert (tmp_path / "page.html").read_text() == "page" and not (tmp_path / "page.html").is_symlink()


def _limited(size: int):
    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))


def test_a_full_device_keeps_the_record_written_before_it(tmp_path):
    """A real fault: files over 40 kB fail (RLIMIT_FSIZE; Python ignores SIGXFSZ, so write() says EFBIG).

    A first run without the limit fills numba's compile cache, so that the fault meets the outputs.
    """
    out = tmp_path / "out"
    subprocess.run([sys.executable, "-m", "mobman_pin.run", *SHORT, "--out", str(tmp_path / "warm")], capture_output=True, timeout=600)
    p = subprocess.run([sys.executable, "-m", "mobman_pin.run", *SHORT, "--out", str(out)], preexec_fn=_limited(40_000),
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    assert p.returncode == 2, p.stderr
    assert p.stderr.strip().splitlines()[-1] == f"error: {out / 'trajectory.npz'}: could not be written: File too large; written: summary.json"
    assert "Traceback" not in p.stderr
    assert sorted(f.name for f in out.iterdir()) == ["summary.json"]  # no temporary, no 0-byte file
    assert json.loads((out / "summary.json").read_text())["status"] == "finished"


def test_a_full_device_under_a_cold_compile_cache_says_so(tmp_path):
    """numba writing its cache into a full device: exit 2 and what to do, not an internal error."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    p = subprocess.run([sys.executable, "-m", "mobman_pin.run", *SHORT, "--out", str(tmp_path / "out")], preexec_fn=_limited(40_000),
                       capture_output=True, text=True, timeout=600, env=env)  # fmt: skip
    assert (p.returncode, p.stderr.strip().splitlines()[-1]) == (2, "error: no room to write a file (numba's compile cache, or another "
                                                                    "file of the run): File too large; free some space (or set "
                                                                    "NUMBA_CACHE_DIR to a folder that has room) and run again")  # fmt: skip


# ---------------------------------------------------------------- signals keep the run
def _signalled(monkeypatch, signum: int, at_row: int) -> None:
    """The run sends itself ``signum`` once its progress passes ``at_row``."""
    real = run_cli.run_scenario

    def run(*args, progress, **kwargs):
        def tick(k: int) -> None:
            progress(k)
            if k >= at_row:
                os.kill(os.getpid(), signum)

        return real(*args, progress=tick, **kwargs)

    monkeypatch.setattr(run_cli, "run_scenario", run)


@pytest.mark.parametrize(("signum", "engine", "code", "t"), [
    (signal.SIGTERM, "compiled", 143, 2.999),  # asked after each simulated second: rows 999, 1999, 2999
    (signal.SIGINT, "pinocchio", 130, 0.3),  # asked every 100 steps
])  # fmt: skip
def test_a_signal_ends_the_run_at_a_step_boundary_and_keeps_it(tmp_path, monkeypatch, capsys, signum, engine, code, t):
    _signalled(monkeypatch, signum, 2000 if engine == "compiled" else 300)
    out = tmp_path / "out"
    got = _run(["--quiet", "--engine", engine, "--out", out], capsys)
    name = signal.Signals(signum).name
    assert got == (code, f"error: stopped by {name} at t = {t:.3f} s; the run so far is in {out}/ (status 'interrupted')")
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["status"], summary["sim_time_s"]) == ("interrupted", pytest.approx(t))
    assert len(np.load(out / "trajectory.npz")["t"]) == round(t / 1e-3) + 1
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handlers are given back


def test_a_signal_before_the_simulation_stops_at_once(tmp_path, monkeypatch, capsys):
    real = run_cli.build_robot

    def build(scenario):
        os.kill(os.getpid(), signal.SIGINT)
        return real(scenario)

    monkeypatch.setattr(run_cli, "build_robot", build)
    assert _run([*SHORT, "--out", tmp_path / "out"], capsys) == (130, "error: stopped by SIGINT; nothing was simulated")
    assert list((tmp_path / "out").iterdir()) == []


@pytest.mark.parametrize("engine", ["pinocchio", "compiled"])
def test_should_stop_ends_a_run_as_interrupted(engine):
    asked = []

    def should_stop() -> bool:
        asked.append(1)
        return len(asked) >= 3

    run = run_scenario(paper_scenario(), engine=engine, should_stop=should_stop)
    assert isinstance(run.error, RunInterrupted) and run.result.status == "interrupted"
    # the third question: after rows 200 (every 100 steps) or 2999 (every simulated second)
    assert len(run.result.t) - 1 == {"pinocchio": 200, "compiled": 2999}[engine]
    assert run.error.result is run.result


# ---------------------------------------------------------------- pages hold only the robot's own files
DAE = """<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><up_axis>Z_UP</up_axis></asset>
  <library_images><image id="tex"><init_from>{texture}</init_from></image></library_images>
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="12">0 0 0 0.1 0 0 0 0.1 0 0 0 0.1</float_array>
      <technique_common><accessor source="#pa" count="4" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="4"><input semantic="VERTEX" source="#v" offset="0"/><p>0 2 1 0 1 3 0 3 2 1 2 3</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"""


@pytest.fixture
def package(tmp_path):
    """A package pkg/ (package.xml, urdf/r.urdf, meshes/m.dae) and a secret file beside it."""
    pkg = tmp_path / "pkg"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "urdf").mkdir()
    (pkg / "package.xml").write_text("<package><name>pkg</name></package>")
    (pkg / "meshes" / "t.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(32))
    (pkg / "meshes" / "notes.png").write_text("not an image")
    (tmp_path / "secret.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    return pkg


def _robot(pkg: Path, mesh: str) -> Path:
    urdf = default_urdf_path().read_text().replace('<sphere radius="0.072"/>', f'<mesh filename="{mesh}"/>', 1)
    (pkg / "urdf" / "r.urdf").write_text(urdf)
    return pkg / "urdf" / "r.urdf"


def _html(pkg: Path, urdf: Path, capsys) -> tuple[int, str]:
    out = pkg.parent / "out"
    return _run([*SHORT, "--robot", urdf, "--wheel-joints", "right_wheel_joint", "left_wheel_joint", "--ee-frame", "A",
                 "--out", out, "--html", out / "p.html"], capsys)  # fmt: skip


@pytest.mark.parametrize(("texture", "why"), [
    ("/etc/hostname", "(at /etc/hostname) is outside the mesh's package {pkg}: a texture is read only from inside it"),
    ("../../secret.obj", "(at {pkg}/../secret.obj) is outside the mesh's package {pkg}: a texture is read only from inside it"),
    ("notes.png", "(at {pkg}/meshes/notes.png) is not an image (PNG, JPEG, GIF, BMP, WebP, TIFF or TGA)"),
    ("gone.png", "(at {pkg}/meshes/gone.png) is missing"),
])  # fmt: skip
def test_a_texture_that_is_not_the_robots_own_image_is_refused(package, texture, why, capsys):
    pytest.importorskip("meshcat")
    (package / "meshes" / "m.dae").write_text(DAE.format(texture=texture))
    code, line = _html(package, _robot(package, "package://pkg/meshes/m.dae"), capsys)
    where = why.format(pkg=package).replace(f"{package}/../", f"{package.parent}/")
    assert (code, line) == (2, f"error: mesh {package}/meshes/m.dae: texture {texture!r} {where}; it would be embedded in the page: "
                               "fix or remove the mesh's <init_from>")  # fmt: skip
    assert not (package.parent / "out" / "summary.json").exists()  # refused before simulating


def test_the_robots_own_texture_goes_into_the_page(package, capsys):
    pytest.importorskip("meshcat")
    (package / "meshes" / "m.dae").write_text(DAE.format(texture="t.png"))
    check_textures([package / "meshes" / "m.dae"])  # no error
    code, line = _html(package, _robot(package, "package://pkg/meshes/m.dae"), capsys)
    assert code == 1 and line.startswith("error: the run did not converge")  # 0.2 s: it ran, and wrote the page
    assert (package.parent / "out" / "p.html").stat().st_size > 0


@pytest.mark.parametrize(("mesh", "resolved", "where"), [
    ("package://pkg/../secret.obj", "{tmp}/secret.obj", "its package 'pkg' (at {tmp}/pkg)"),
    ("../../secret.obj", "{tmp}/secret.obj", "the URDF's package {tmp}/pkg"),
])  # fmt: skip
def test_a_mesh_path_out_of_its_package_is_refused(package, mesh, resolved, where, capsys):
    code, line = _run([*SHORT, "--robot", _robot(package, mesh), "--wheel-joints", "right_wheel_joint", "left_wheel_joint",
                       "--ee-frame", "A", "--out", package.parent / "out"], capsys)  # fmt: skip
    tmp = package.parent
    assert (code, line) == (2, f"error: {package}/urdf/r.urdf: field 'robot': mesh {mesh!r} resolves to {resolved.format(tmp=tmp)}, outside "
                               f"{where.format(tmp=tmp)}: a mesh is read only from inside its package (name a file inside it, "
                               "or give the path absolute)")  # fmt: skip


# ---------------------------------------------------------------- bounded work
def test_a_route_graph_past_its_corner_limit_is_refused(monkeypatch):
    from mobman_pin.exceptions import ScenarioError
    from mobman_pin.planner import route

    monkeypatch.setattr(route, "MAX_CORNERS", 10)
    with pytest.raises(ScenarioError) as err:
        run_scenario(paper_scenario().replace(duration=0.1))
    corners = int(str(err.value).split(" corners")[0].rsplit(" ", 1)[1])
    assert corners > 10
    assert str(err.value) == (f"the route planner's visibility graph would have {corners} corners (2 obstacle footprints), more than the 10 "
                              "it checks pair by pair: merge small obstacles into fewer shapes, or use planner = 'field'")  # fmt: skip


def test_a_mesh_past_the_face_limit_is_measured_as_its_hull(tmp_path, monkeypatch):
    trimesh = pytest.importorskip("trimesh")
    from mobman_pin import DescriptionWarning, MobileManipulator
    from mobman_pin.geometry import pieces
    from mobman_pin.geometry.proximity import RobotProximity

    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.05)  # 1280 triangles
    sphere.export(tmp_path / "ball.stl")
    urdf = default_urdf_path().read_text().replace(
        '<link name="A">', '<link name="A">\n    <collision><geometry><mesh filename="ball.stl"/></geometry></collision>', 1)
    (tmp_path / "r.urdf").write_text(urdf)
    robot = MobileManipulator.from_urdf(tmp_path / "r.urdf")
    monkeypatch.setattr(pieces, "MAX_FACES", 1000)
    monkeypatch.setattr(pieces, "decompose", lambda *a, **k: pytest.fail("a mesh past the face limit was cut into pieces"))
    with pytest.warns(DescriptionWarning, match=r"^link geometry 'A_0' has 1280 triangles, more than the 1000 convex pieces are cut "
                                                r"from: it is measured as its convex hull \(simplify the mesh for pieces\)$"):
        prox = RobotProximity(robot, [])
    hull = prox.hulls[prox.link_names.index("A_0")]
    assert hull is not None
    # the one hull holds every vertex of the mesh, conservative as the pieces are: within 1e-8 m of its facet planes
    # (the STL stores float32 coordinates, 4e-9 m apart at 5 cm)
    from scipy.spatial import ConvexHull

    planes = ConvexHull(hull.vertices).equations
    assert np.max(np.asarray(sphere.vertices) @ planes[:, :3].T + planes[:, 3]) < 1e-8


def test_a_joint_name_with_a_quote_runs(tmp_path, capsys):
    from bad_inputs import FILES

    urdf = tmp_path / "quote.urdf"
    urdf.write_text(FILES["quote.urdf"])
    code, line = _run([*SHORT, "--robot", urdf, "--wheel-joints", "right'wheel", "left_wheel_joint", "--out", tmp_path / "out"], capsys)
    assert (code, line) == (1, "error: the run did not converge: ran the full 0.2 s (status finished)")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert "the'ta2" in summary["joint_names"]


# ---------------------------------------------------------------- missing visuals (issue 37)
def test_a_missing_visual_mesh_is_drawn_from_the_collision_geometry(tmp_path):
    from mobman_pin import DescriptionError, DescriptionWarning, MobileManipulator

    text = default_urdf_path().read_text()
    link3 = text.index('<link name="link3">')
    vis = text.index('<cylinder length="0.4" radius="0.048"/>', link3)  # link3's visual (its collision follows)
    text = text[:vis] + '<mesh filename="gone3.stl"/>' + text[vis + len('<cylinder length="0.4" radius="0.048"/>'):]
    text = text.replace('<sphere radius="0.072"/>', '<mesh filename="goneA.stl"/>', 1)  # A: a visual, no collision
    (tmp_path / "r.urdf").write_text(text)
    with pytest.warns(DescriptionWarning) as got:
        robot = MobileManipulator.from_urdf(tmp_path / "r.urdf")
    assert [str(w.message) for w in got if "visual mesh" in str(w.message)] == [
        f"{tmp_path / 'r.urdf'}: link 'link3': visual mesh 'gone3.stl' not found; drawn as its collision cylinder (the dynamics and "
        "the distances use the collision geometry only)",
        f"{tmp_path / 'r.urdf'}: link 'A': visual mesh 'goneA.stl' not found; not drawn (the link has no collision geometry) (the "
        "dynamics and the distances use the collision geometry only)",
    ]
    drawn = {g.name.rsplit("_", 1)[0]: type(g.geometry).__name__ for g in robot.visual_model.geometryObjects}
    assert drawn["link3"] == "Cylinder" and "A" not in drawn
    missing = text.replace('<cylinder length="0.4" radius="0.048"/>\n      </geometry>\n    </collision>',
                           '<mesh filename="gone_collision.stl"/>\n      </geometry>\n    </collision>', 1)
    assert missing != text
    (tmp_path / "c.urdf").write_text(missing)
    with pytest.raises(DescriptionError, match=r"mesh 'gone_collision\.stl' not found: looked for .*gone_collision\.stl"):
        MobileManipulator.from_urdf(tmp_path / "c.urdf")


# ---------------------------------------------------------------- first runs that talk (issue 37)
def _stderr_on_a_terminal(code: str, env: dict) -> str:
    """What ``python -c code`` writes to stderr when stderr is a terminal (a pseudo-terminal here)."""
    import fcntl
    import pty
    import struct
    import termios

    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # a terminal 100 columns wide (tqdm reads it)
    p = subprocess.Popen([sys.executable, "-c", code], stderr=slave, stdout=subprocess.DEVNULL, env=env)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:  # the child closed its end
            break
        if not data:
            break
        chunks.append(data)
    p.wait(timeout=300)
    os.close(master)
    return b"".join(chunks).decode("utf-8", "replace")


def test_a_first_cut_into_pieces_says_so_once_on_a_terminal(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    pytest.importorskip("tqdm")
    cup = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    cup.export(tmp_path / "cup.stl")
    urdf = default_urdf_path().read_text().replace(
        '<link name="A">', '<link name="A">\n    <collision><geometry><mesh filename="cup.stl"/></geometry></collision>', 1)
    (tmp_path / "r.urdf").write_text(urdf)
    code = (f"from mobman_pin import MobileManipulator; from mobman_pin.geometry.proximity import RobotProximity; "
            f"RobotProximity(MobileManipulator.from_urdf({str(tmp_path / 'r.urdf')!r}), [])")  # fmt: skip
    env = {**os.environ, "MOBMAN_PIN_CACHE": str(tmp_path / "cache")}
    first = _stderr_on_a_terminal(code, env)
    assert f"cutting 1 mesh link(s) into convex pieces (once: kept in {tmp_path / 'cache' / 'pieces'}) ..." in first
    assert "convex pieces: 0/1 |" in first  # the bar, with its count (cleared when done)
    assert "convex pieces" not in _stderr_on_a_terminal(code, env)  # cached: nothing to say
