"""Meshcat in the browser: a live replay and a self-contained HTML animation.

The robot is drawn by Pinocchio's MeshcatVisualizer from the URDF's visual
geometry (with the wheel joints, so that the wheels spin by their integrated
angles), together with the obstacles (the scanned part in red, the unseen rest
of a scanned obstacle transparent), the goal, and the paths of A and of the
base point.

``export_html`` needs no server: a recording stand-in for meshcat's window
collects the drawing commands and writes them, with meshcat's viewer script,
into one HTML file that plays offline. Open it with ``#t=SECONDS`` appended to
the URL to show a fixed time of the animation instead of playing it.

meshcat is optional: without it these functions raise
:class:`~mobman_pin.DependencyError` with the install hint, and the rest of
the package works.
"""

from __future__ import annotations

import base64
import json
import sys
import time
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import browser
from .browser import find_chromium as find_chromium  # re-exported: whether screenshots can be taken
from .exceptions import DependencyError, DescriptionWarning
from .geometry.footprint import base_extent
from .geometry.obstacles import Obstacle, ScannedObstacle
from .outputs import write_file
from .page_inputs import check_textures

if TYPE_CHECKING:  # pragma: no cover
    from .pipeline import Run

INSTALL_HINT = "the viewer needs meshcat: pip install 'mobman-pin[viewer]' (or pip install meshcat)"
FPS = 30


def require_meshcat() -> Any:
    """Import meshcat, or raise DependencyError with the install hint."""
    try:
        import meshcat  # noqa: F401
        import meshcat.geometry  # noqa: F401
        import umsgpack  # noqa: F401
    except ImportError as exc:
        raise DependencyError(INSTALL_HINT) from exc
    return meshcat


def as_one_obj(geometry: dict) -> None:
    """Rewrite an OBJ mesh of several objects as one OBJ object, in place.

    meshcat's viewer merges an OBJ's objects (``o`` or ``g`` lines) into one geometry, and gets
    null when their attributes differ: the link is then missing from the page (Albert's Panda
    link5, link6 and hand: its hand was drawn apart from an arm that ended at link4). trimesh
    writes the mesh again as one object; every other geometry is left as it is.
    """
    if geometry.get("type") not in ("_meshfile", "_meshfile_geometry") or geometry.get("format") != "obj":
        return
    data = geometry["data"]
    data = getattr(data, "data", data)  # meshcat may pack a file's bytes as a msgpack Ext
    text = data if isinstance(data, str) else bytes(data).decode("utf-8", "replace")
    if sum(line[:2] in ("o ", "g ") for line in text.splitlines()) <= 1:
        return
    import io

    import trimesh

    mesh = trimesh.load(io.BytesIO(text.encode()), file_type="obj", force="mesh")
    geometry["data"] = mesh.export(file_type="obj")  # type: ignore[call-arg]  # trimesh: file_obj=None returns the text


class _RecordingWindow:
    """Stands in for meshcat's ViewerWindow: keeps the latest command per (type, path, property)."""

    def __init__(self) -> None:
        self.commands: dict[tuple[str, str, str], bytes] = {}

    def send(self, command: Any) -> None:
        import umsgpack

        data = command.lower()
        if data["type"] == "set_object":
            for geometry in data["object"].get("geometries", []):
                as_one_obj(geometry)
        key = (data["type"], data["path"], str(data.get("property", "")))
        self.commands.pop(key, None)  # re-insert: the newest command goes last
        self.commands[key] = umsgpack.packb(data)

    def static_html(self) -> str:
        import meshcat

        js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
        cmds = "\n".join(  # one after the other, in the order they were sent
            f'loading = loading.then(() => fetch("data:application/octet-binary;base64,{base64.b64encode(b).decode()}"))'
            ".then(r => r.arrayBuffer()).then(b => viewer.handle_command_bytearray(new Uint8Array(b)))"
            f'.catch(e => window.mobmanFailed.push({json.dumps(path)} + ": " + String(e)));'  # it costs only itself
            for (_, path, _), b in self.commands.items()
        )
        return _PAGE.format(js=js, commands=cmds)


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>mobman_pin: the paper's scenario</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>{js}</script>
<script>
// window.mobmanReady: true once every command is decoded, the #t seek done and two frames drawn (for screenshots)
window.mobmanReady = false;
window.mobmanFailed = [];  // the commands meshcat could not handle, with their errors
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var loading = Promise.resolve();
{commands}
loading.then(function () {{
  function ready() {{
    requestAnimationFrame(function () {{ requestAnimationFrame(function () {{ window.mobmanReady = true; }}); }});
  }}
  // #t=SECONDS: pause the animation at that time (for screenshots and reports)
  var m = /t=([0-9.]+)/.exec(window.location.hash);
  if (!m) {{ ready(); return; }}
  var t = parseFloat(m[1]);
  var timer = setInterval(function () {{
    var a = viewer.animator;
    if (a && a.actions && a.actions.length > 0) {{
      clearInterval(timer); a.pause(); a.seek(t); viewer.set_dirty(); ready();
    }}
  }}, 20);
}});
</script>
</body>
</html>
"""


def _full_configurations(run: Run, times: np.ndarray) -> list[np.ndarray]:
    """Pinocchio configurations at ``times``: q with the wheels turned by their integrated angles."""
    robot, r = run.robot, run.result
    wheel_angle = np.concatenate([np.zeros((1, 2)), np.cumsum(0.5 * (r.v[1:, :2] + r.v[:-1, :2]) * np.diff(r.t)[:, None], axis=0)])
    wheel_q = [robot.model.joints[robot.model.getJointId(n)] for n in robot.wheel_joints]
    out = []
    for t in times:
        k = min(int(np.searchsorted(r.t, t)), len(r.t) - 1)
        qf = robot.model_configuration(r.q[k])
        for i, j in enumerate(wheel_q):
            angle = wheel_angle[k, i]
            if j.nq == 2:
                qf[j.idx_q : j.idx_q + 2] = np.cos(angle), np.sin(angle)
            else:
                qf[j.idx_q] = angle
        out.append(qf)
    return out


def _rgb(r: float, g: float, b: float) -> int:
    return (int(255 * r) << 16) + (int(255 * g) << 8) + int(255 * b)


def _draw_obstacle(vis: Any, name: str, obs: Obstacle, unseen: bool = False) -> None:
    import meshcat.geometry as g

    if unseen:  # what the sensor has not seen: a wireframe
        mat = g.MeshBasicMaterial(color=_rgb(0.3, 0.3, 0.35), wireframe=True, opacity=0.6, transparent=True)
    else:
        mat = g.MeshLambertMaterial(color=_rgb(0.55, 0.55, 0.6))
    drawing = obs.drawing()
    vis[name].set_object(g.TriangularMeshGeometry(drawing.vertices, drawing.triangles), mat)


def scene_box(run: Run) -> tuple[np.ndarray, np.ndarray]:
    """The floor's box (lo, hi) (2,) [m] the picture frames: the base's path, its goal and every obstacle.

    The margin is three base radii (at least 0.5 m), so that a small robot on a short run is not lost in a
    fixed 1.5 m border.
    """
    goal = [] if run.scenario.q_goal is None else [np.asarray(run.scenario.q_goal, dtype=float)[None, :2]]
    pts = [run.result.q[:, :2], *goal] + [o.drawing().outline for o in run.scenario.obstacles]
    xy = np.vstack([p for p in pts if len(p)])
    margin = max(0.5, 3.0 * base_extent(run.robot).radius_L)
    return np.min(xy, axis=0) - margin, np.max(xy, axis=0) + margin


def check_robot_files(robot: Any) -> None:
    """Refuse a robot whose visual meshes would put files from outside their packages into a page (:mod:`.page_inputs`).

    Raises:
        DescriptionError: a texture outside its mesh's package, missing, or not an image.
    """
    check_textures([Path(g.meshPath) for g in robot.visual_model.geometryObjects if g.meshPath])


def build_scene(root: Any, run: Run) -> tuple[Any, Any]:
    """Draw the robot, obstacles, goal and paths under meshcat visualizer ``root``.

    Everything goes under ``root["scene"]``, shifted so that the middle of the
    run is at the origin (the point the camera orbits). Returns that node and
    Pinocchio's MeshcatVisualizer.

    Raises:
        DescriptionError: a mesh's texture that may not go into a page (:func:`check_robot_files`).
    """
    require_meshcat()
    check_robot_files(run.robot)
    import meshcat.geometry as g
    import meshcat.transformations as tf
    from pinocchio.visualize import MeshcatVisualizer

    robot, r = run.robot, run.result
    floor_z = -robot.drive.R
    vis = root["scene"]
    root["/Background"].set_property("top_color", [0.97, 0.97, 0.97])
    root["/Background"].set_property("bottom_color", [0.82, 0.84, 0.86])
    ee, base = run.path_rows
    lo, hi = scene_box(run)
    vis["floor"].set_object(g.Box([hi[0] - lo[0], hi[1] - lo[1], 0.01]), g.MeshLambertMaterial(color=_rgb(0.75, 0.77, 0.74)))
    vis["floor"].set_transform(tf.translation_matrix([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, floor_z - 0.005]))
    for i, obs in enumerate(run.scenario.obstacles):
        if isinstance(obs, ScannedObstacle):
            _draw_obstacle(vis, f"obstacles/{i}/unseen", obs.source, unseen=True)
            vis[f"obstacles/{i}/scan"].set_object(
                g.TriangularMeshGeometry(obs.points, obs.triangles), g.MeshLambertMaterial(color=_rgb(0.85, 0.1, 0.15))
            )
        else:
            _draw_obstacle(vis, f"obstacles/{i}", obs)
    step = max(1, len(r.t) // 800)
    paths = []
    if ee is not None:
        paths.append(("paths/A", r.X[::step, ee : ee + 3], _rgb(1.0, 0.45, 0.0)))
    base_xy = r.X[::step, base : base + 2] if base is not None else r.q[::step, :2]
    paths.append(("paths/base", np.column_stack([base_xy, np.full(len(base_xy), floor_z + 0.01)]), _rgb(0.1, 0.3, 0.9)))
    for name, pts, color in paths:
        vis[name].set_object(g.PointCloud(pts.T, np.tile(np.array([[(color >> 16) / 255], [((color >> 8) & 255) / 255], [(color & 255) / 255]]), len(pts)), size=0.03))
    X_d = run.X_d
    if ee is not None:
        vis["goal/A"].set_object(g.Sphere(0.05), g.MeshLambertMaterial(color=_rgb(0.1, 0.75, 0.2)))
        vis["goal/A"].set_transform(tf.translation_matrix(X_d[ee : ee + 3]))
    if base is not None:
        vis["goal/base"].set_object(g.Cylinder(0.01, 0.12), g.MeshLambertMaterial(color=_rgb(0.1, 0.75, 0.2)))
        vis["goal/base"].set_transform(tf.translation_matrix([X_d[base], X_d[base + 1], floor_z + 0.01]) @ tf.rotation_matrix(np.pi / 2, [1, 0, 0]))
    center = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0])
    vis.set_transform(tf.translation_matrix(-center))
    span = float(max(hi - lo))
    # the camera's "rotated" frame is y-up: [x, z, -y] of the world
    root["/Cameras/default/rotated/<object>"].set_property("position", [0.42 * span, 0.5 * span, 0.42 * span])
    root["/Grid"].set_property("visible", False)
    root["/Axes"].set_property("visible", False)
    viz = MeshcatVisualizer(robot.model, robot.visual_model, robot.visual_model)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName="mobman")
    viz.display(_full_configurations(run, np.array([0.0]))[0])
    return vis, viz


def _animate(vis: Any, viz: Any, run: Run) -> None:
    from meshcat.animation import Animation

    times = np.arange(0.0, run.result.t[-1] + 1e-9, 1.0 / FPS)
    anim = Animation(default_framerate=FPS)
    for i, qf in enumerate(_full_configurations(run, times)):
        with anim.at_frame(vis, i) as frame:
            viz.viewer = frame
            viz.display(qf)
    viz.viewer = vis
    vis.set_animation(anim, play=True, repetitions=1)


def export_html(run: Run, path: str | Path) -> tuple[int, float]:
    """Write a self-contained HTML animation of ``run``; returns (size in bytes, seconds taken).

    Raises:
        OutputError: the page could not be written (the file at ``path`` is left as it was).
    """
    meshcat = require_meshcat()
    start = time.perf_counter()
    window = _RecordingWindow()
    vis, viz = build_scene(meshcat.Visualizer(window=window), run)
    _animate(vis, viz, run)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    page = window.static_html()
    write_file(path, lambda tmp: tmp.write_text(page))  # whole or not at all
    return path.stat().st_size, time.perf_counter() - start


def replay_live(run: Run, hold: bool | None = None) -> None:
    """Open a meshcat server on loopback, print its URL and replay the run at real-time speed.

    The server (meshcat's default) binds to 127.0.0.1 only. With ``hold``
    (default: when stdin is a terminal) it waits for Enter before closing.
    """
    meshcat = require_meshcat()
    import sys

    root = meshcat.Visualizer()  # starts meshcat-server on 127.0.0.1
    print(f"meshcat viewer: {root.url()}", flush=True)
    vis, viz = build_scene(root, run)
    times = np.arange(0.0, run.result.t[-1] + 1e-9, 1.0 / FPS)
    t0 = time.perf_counter()
    for t, qf in zip(times, _full_configurations(run, times), strict=True):
        viz.display(qf)
        delay = t - (time.perf_counter() - t0)
        if delay > 0:
            time.sleep(delay)
    _animate(vis, viz, run)  # leaves the animation in the viewer, to scrub
    if hold if hold is not None else sys.stdin.isatty():
        input("replay done; press Enter to close the viewer ")


def screenshot(html: str | Path, png: str | Path, t: float | None = None, size: tuple[int, int] = (1000, 750), timeout: float = 300.0) -> Path:
    """Render ``html`` (at animation time ``t`` [s], or playing) in headless Chromium to ``png``.

    The page is shot once it has decoded every command and drawn (:mod:`mobman_pin.browser`), however
    long that takes up to ``timeout`` [s]: a fixed budget shot large exports half-built, or hung.

    Raises:
        DependencyError: no Chromium is installed, it failed, or the page was not ready within ``timeout``.

    Warns:
        DescriptionWarning: objects the page could not draw (the export lists them in ``window.mobmanFailed``).
    """
    url = Path(html).resolve().as_uri() + (f"#t={t:.3f}" if t is not None else "")
    shot, failed = browser.render(url, Path(png).resolve(), size, timeout, what=str(html), report="window.mobmanFailed || []")
    if failed:
        warnings.warn(
            f"{html}: {len(failed)} object(s) meshcat could not draw, missing from the picture: {'; '.join(failed[:3])}"
            + (" ..." if len(failed) > 3 else ""),
            DescriptionWarning, stacklevel=2,
        )  # fmt: skip
    return shot


def main(argv: list[str] | None = None) -> int:
    """``python -m mobman_pin.viewer RUN.html --png OUT.png [--time T]``: a screenshot of an export.

    RUN.html is an input: an animation written by ``python -m mobman_pin.run --html RUN.html``.
    It is read, never written. Exit 0 on success, 2 for bad arguments (a missing input, an
    unwritable or clashing output) or a missing Chromium.
    """
    import argparse

    p = argparse.ArgumentParser(
        prog="python -m mobman_pin.viewer",
        description="Screenshot an animation written by `python -m mobman_pin.run --html RUN.html` "
        "(headless Chromium, software WebGL). RUN.html is read, never written.",
    )
    p.add_argument("html", type=Path, help="the animation to read (from python -m mobman_pin.run --html)")
    p.add_argument("--png", type=Path, required=True, help="the screenshot to write")
    p.add_argument("--time", type=float, default=None, help="animation time of the screenshot [s] (default: none, playing)")
    p.add_argument("--size", type=int, nargs=2, metavar=("WIDTH", "HEIGHT"), default=(1000, 750),
                   help="the screenshot's size [pixels], each in [64, 4096] (default 1000 750)")  # fmt: skip
    ns = p.parse_args(argv)

    def fail(message: str) -> int:
        print(f"error: {message}", file=sys.stderr)
        return 2

    if not ns.html.is_file():
        return fail(f"{ns.html}: no such file; write one with python -m mobman_pin.run --html {ns.html}")
    if ns.png.resolve() == ns.html.resolve():
        return fail(f"--png {ns.png} is the input animation; choose another file")
    if ns.time is not None and not (np.isfinite(ns.time) and ns.time >= 0.0):
        return fail(f"--time {ns.time}: expected a time >= 0 [s]")
    if not all(64 <= n <= 4096 for n in ns.size):
        return fail(f"--size {ns.size[0]} {ns.size[1]}: expected a width and a height in [64, 4096] pixels")
    if not ns.png.resolve().parent.is_dir():
        return fail(f"--png {ns.png}: its folder {ns.png.resolve().parent} does not exist")
    try:
        print(f"wrote {screenshot(ns.html, ns.png, ns.time, size=tuple(ns.size))}")
    except DependencyError as exc:
        return fail(str(exc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
