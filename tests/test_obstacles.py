"""Obstacle distances by coal against analytic values; the scan of eq. 15."""

from __future__ import annotations

import coal
import numpy as np
import pytest

from mobman_pin import InputError, ScenarioError
from mobman_pin.geometry.obstacles import Box, Cylinder, ScannedObstacle, Sphere


def test_sphere_distance_analytic(rng):
    s = Sphere(center=np.array([1.0, -2.0, 0.5]), radius=0.7)
    for _ in range(50):
        p = rng.uniform(-5, 5, 3)
        pr = s.distance_to_point(p)
        assert pr.distance == pytest.approx(np.linalg.norm(p - s.center) - 0.7, abs=1e-9)
        np.testing.assert_allclose(pr.gradient, (p - s.center) / np.linalg.norm(p - s.center), atol=1e-9)
        # a sphere of radius r around the point: the distance drops by r
        assert s.distance_to_point(p, radius=0.1).distance == pytest.approx(pr.distance - 0.1, abs=1e-9)


def _box_distance(p, center, half, yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    local = R.T @ (p - center)
    outside = np.maximum(np.abs(local) - half, 0.0)
    return np.linalg.norm(outside) if np.any(outside > 0) else -np.min(half - np.abs(local))


def test_box_distance_analytic(rng):
    b = Box(center=np.array([0.5, 1.0, 0.3]), size=(1.0, 0.6, 0.8), yaw=0.7)
    for _ in range(50):
        p = rng.uniform(-4, 4, 3)
        expected = _box_distance(p, b.center, np.array(b.size) / 2, 0.7)
        if expected > 0:
            assert b.distance_to_point(p).distance == pytest.approx(expected, abs=1e-9)


def test_cylinder_distance_analytic(rng):
    c = Cylinder(center=np.array([2.0, 0.0, 0.5]), radius=0.3, height=1.2)
    for _ in range(50):
        p = rng.uniform(-3, 5, 3)
        radial = max(np.hypot(p[0] - 2.0, p[1]) - 0.3, 0.0)
        axial = max(abs(p[2] - 0.5) - 0.6, 0.0)
        if radial > 0 or axial > 0:
            assert c.distance_to_point(p).distance == pytest.approx(np.hypot(radial, axial), abs=1e-9)


def test_distance_between_geometries():
    s = Sphere(center=np.array([0.0, 0.0, 0.0]), radius=0.5)
    pr = s.distance(coal.Box(0.2, 0.2, 0.2), coal.Transform3s(np.eye(3), np.array([2.0, 0.0, 0.0])))
    assert pr.distance == pytest.approx(2.0 - 0.5 - 0.1)
    np.testing.assert_allclose(pr.robot_point, [1.9, 0, 0], atol=1e-9)
    np.testing.assert_allclose(pr.obstacle_point, [0.5, 0, 0], atol=1e-9)


@pytest.fixture(scope="module")
def scan():
    ball = Sphere(center=np.array([3.0, 0.0, 0.5]), radius=0.5, name="ball")
    return ScannedObstacle(ball, sensor=[0.0, 0.0, 0.5], box=((-10, 10), (-0.3, 0.4), (0.2, 10.0)), resolution=0.02)


def test_scan_keeps_only_the_box_and_the_facing_side(scan):
    box = scan.box
    assert np.all((scan.points > box[:, 0]) & (scan.points < box[:, 1]))
    normals = (scan.points - scan.source.center) / 0.5
    assert np.all(np.einsum("ij,ij->i", normals, scan.sensor - scan.points) > 0)
    # the box really clips: the full facing hemisphere reaches y = -0.5 and z = 0
    assert scan.points[:, 1].min() > -0.3 and scan.points[:, 2].min() > 0.2
    assert len(scan.points) > 100


def test_scan_distance_is_to_the_seen_part_only(scan):
    # in front of the scan: as to the full sphere, up to the mesh's chord error
    front = np.array([2.0, 0.05, 0.6])
    assert scan.distance_to_point(front).distance == pytest.approx(scan.source.distance_to_point(front).distance, abs=2e-3)
    # behind the ball (the unseen side): farther from the scan than from the full ball
    behind = np.array([4.0, 0.0, 0.5])
    assert scan.distance_to_point(behind).distance > scan.source.distance_to_point(behind).distance + 0.5
    # below the box (z < 0.2): the nearest seen point is at the box's edge
    low = np.array([2.3, 0.0, -0.2])
    assert scan.distance_to_point(low).obstacle_point[2] >= 0.2 - 1e-9


def test_scan_gradient_against_finite_differences(scan):
    h = 1e-6
    p = np.array([2.1, 0.1, 0.7])
    g = scan.distance_to_point(p).gradient
    fd = np.array([(scan.distance_to_point(p + h * e).distance - scan.distance_to_point(p - h * e).distance) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(g, fd, atol=1e-5)


def test_bad_obstacles():
    ball = Sphere(center=np.array([3.0, 0.0, 0.5]), radius=0.5, name="ball")
    with pytest.raises(ScenarioError, match=r"sees nothing of 'ball' inside box"):
        ScannedObstacle(ball, sensor=[0.0, 0.0, 0.5], box=((10, 11), (0, 1), (0, 1)))
    with pytest.raises(ScenarioError, match=r"scan box must be \(\(a1, b1\), \(a2, b2\), \(a3, b3\)\) with a_i < b_i"):
        ScannedObstacle(ball, sensor=[0.0, 0.0, 0.5], box=((1, 0), (0, 1), (0, 1)))
    with pytest.raises(InputError, match=r"^sphere radius must be a positive finite number, got -1.0$"):
        Sphere(center=np.zeros(3), radius=-1.0)
    with pytest.raises(InputError, match=r"^box center must have shape \(3,\), got shape \(2,\)$"):
        Box(center=np.zeros(2))
    with pytest.raises(ScenarioError, match=r"^box size must be positive in every axis, got \[1.0, 0.0, 1.0\]$"):
        Box(center=np.zeros(3), size=(1.0, 0.0, 1.0))
    with pytest.raises(InputError, match=r"^cylinder height must be a positive finite number, got 0.0$"):
        Cylinder(center=np.zeros(3), height=0.0)


def test_a_scan_s_size_is_known_before_it_is_made():
    """surface_size (the memory check of a scan) counts what surface() makes, at fine and coarse resolutions."""
    from mobman_pin import Box, Cylinder, Sphere

    shapes = [Sphere(center=[3, 3, 0.7], radius=0.22), Box(center=[3, 3, 0.5], size=(1, 0.5, 0.4)), Cylinder(center=[3, 3, 0.5], radius=0.3, height=1)]
    for shape in shapes:
        for res in (0.5, 0.08, 0.01, 0.003):
            assert shape.surface_size(res) == len(shape.surface(res)[0]), (shape, res)
