"""Paths (eq. 8, lines, explicit poses) and clearance from circles."""

from __future__ import annotations

import numpy as np

from redres.planar.obstacles import point_clearance, segment_clearance
from redres.planar.paths import circle_path, line_path


def test_circle_path_follows_eq_8() -> None:
    step = np.radians(3.0)
    poses = circle_path(np.array([0.2, 0.0]), 0.03, 0.0, step, 120, 5 * np.pi)
    assert poses.shape == (120, 3)
    i = np.arange(1, 121)
    np.testing.assert_allclose(poses[:, 0], 0.2 + 0.03 * np.cos(i * step))
    np.testing.assert_allclose(poses[:, 1], 0.03 * np.sin(i * step))
    np.testing.assert_allclose(poses[:, 2], 5 * np.pi + i * step)
    # Pose 120 closes the circle where pose 0 would be.
    np.testing.assert_allclose(poses[-1, :2], [0.23, 0.0], atol=1e-15)


def test_line_path_excludes_start_and_ends_at_end() -> None:
    poses = line_path(np.array([0.0, 0.0, 0.0]), np.array([1.0, 2.0, 0.4]), 4)
    np.testing.assert_allclose(poses[0], [0.25, 0.5, 0.1])
    np.testing.assert_allclose(poses[-1], [1.0, 2.0, 0.4])


def test_point_clearance_to_surface() -> None:
    centers = np.array([[0.0, 0.0], [3.0, 0.0]])
    radii = np.array([1.0, 0.5])
    points = np.array([[2.0, 0.0], [0.0, 0.5]])
    np.testing.assert_allclose(
        point_clearance(points, centers, radii), [[1.0, 0.5], [-0.5, np.hypot(3, 0.5) - 0.5]]
    )


def test_segment_clearance_uses_closest_point() -> None:
    centers = np.array([[0.0, 1.0]])
    radii = np.array([0.25])
    # Segment along x from -1 to 1: closest point (0, 0), clearance 1 - 0.25.
    d = segment_clearance(np.array([[-1.0, 0.0]]), np.array([[1.0, 0.0]]), centers, radii)
    np.testing.assert_allclose(d, [[0.75]])
    # Segment from (1, 0) to (2, 0): closest point is its end (1, 0).
    d = segment_clearance(np.array([[1.0, 0.0]]), np.array([[2.0, 0.0]]), centers, radii)
    np.testing.assert_allclose(d, [[np.sqrt(2) - 0.25]])
