"""``control_point_jacobian`` of the planar arm against finite differences and the tool Jacobian."""

from __future__ import annotations

import numpy as np
import pytest

from redres.planar.robot import PlanarRobot


def _points(rng: np.random.Generator, n: int) -> np.ndarray:
    links = rng.integers(1, n + 1, size=6)
    fractions = rng.uniform(0.0, 1.0, size=6)
    fractions[:2] = (0.0, 1.0)  # the joints themselves are control points too
    return np.column_stack([links, fractions])


@pytest.mark.parametrize("n", [2, 4, 7])
def test_matches_central_differences(n: int, rng: np.random.Generator) -> None:
    robot = PlanarRobot(rng.uniform(0.05, 0.4, size=n), base=rng.normal(size=2))
    points = _points(rng, n)
    h = 1e-6
    for q in rng.uniform(-np.pi, np.pi, size=(20, n)):
        numeric = np.stack(
            [
                (robot.control_points(q + h * e, points) - robot.control_points(q - h * e, points))
                / (2 * h)
                for e in np.eye(n)
            ],
            axis=-1,
        )
        analytic = robot.control_point_jacobian(q, points)
        assert analytic.shape == (points.shape[0], 2, n)
        np.testing.assert_allclose(analytic, numeric, atol=1e-8)


def test_joints_beyond_the_link_do_not_move_the_point(rng: np.random.Generator) -> None:
    robot = PlanarRobot(np.array([0.12, 0.12, 0.10, 0.05]))
    jac = robot.control_point_jacobian(rng.normal(size=4), np.array([[2, 0.5]]))
    np.testing.assert_array_equal(jac[0, :, 2:], 0.0)
    assert np.all(np.abs(jac[0, :, :2]).sum(axis=0) > 0)


def test_tool_tip_rows_equal_the_end_effector_jacobian(rng: np.random.Generator) -> None:
    robot = PlanarRobot(np.array([0.3, 0.2, 0.1, 0.05]), base=np.array([0.1, -0.2]))
    q = rng.uniform(-np.pi, np.pi, size=(3, 5, 4))
    tip = robot.control_point_jacobian(q, np.array([[4, 1.0]]))
    assert tip.shape == (3, 5, 1, 2, 4)
    np.testing.assert_allclose(tip[..., 0, :, :], robot.jacobian(q)[..., :2, :], atol=1e-14)
