"""The spatial verifier's own distances (plain math, no solver code) against dense sampling
and against the solver's exact ones, on seeded random segments and boxes."""

from __future__ import annotations

import numpy as np
import pytest

from redres.spatial.distances import box_sdf, segment_box_sdf
from redres.spatial.shapes import BoxObstacle, HalfspaceObstacle, SphereObstacle
from redres.spatial.verify_distances import (
    CapsuleClearance,
    Vec,
    _box_signed,
    _BoxFrame,
    _distance,
    _segment_box_local,
    _segment_segment,
)


def _vec(x: np.ndarray) -> tuple[float, float, float]:
    return (float(x[0]), float(x[1]), float(x[2]))


def test_verifier_segment_box_against_sampling_and_the_solver() -> None:
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 1.0, 4001)[:, None]
    inside = 0
    for k in range(400):
        half = rng.uniform(0.02, 0.5, 3)
        a = rng.uniform(-0.8, 0.8, 3)
        b = a + rng.normal(0.0, 0.4, 3)
        if k % 10 == 0:
            b = a.copy()  # a point
        elif k % 10 == 1:
            b = a + np.array([0.0, 0.7, 0.0])  # parallel to two faces
        ours = _segment_box_local(_vec(a), _vec(b), _vec(half))
        sampled = float(np.min(box_sdf(a + t * (b - a), half)))
        step = float(np.linalg.norm(b - a)) / 4000
        assert ours <= sampled + 1e-12
        assert ours >= sampled - step - 1e-12
        assert ours == pytest.approx(float(segment_box_sdf(a, b, half)), abs=1e-12)
        inside += ours < 0
    assert inside >= 25  # the penetrating branch ran


def _every_feature(a: Vec, b: Vec, half: Vec) -> float:
    """The apart case's minimum over both ends and all 12 edges, none skipped."""
    best = min(_box_signed(a, half), _box_signed(b, half))
    for axis in range(3):
        i, j = (k for k in range(3) if k != axis)
        for s1 in (-1.0, 1.0):
            for s2 in (-1.0, 1.0):
                p, q = [0.0] * 3, [0.0] * 3
                p[i] = q[i] = s1 * half[i]
                p[j] = q[j] = s2 * half[j]
                p[axis], q[axis] = -half[axis], half[axis]
                best = min(best, _segment_segment(a, b, (p[0], p[1], p[2]), (q[0], q[1], q[2])))
    return best


def test_skipping_edges_out_of_the_segments_reach_gives_the_same_distance() -> None:
    rng = np.random.default_rng(11)
    apart = 0
    for k in range(3000):
        half = _vec(rng.uniform(0.02, 0.5, 3))
        a = rng.uniform(-1.0, 1.0, 3)
        b = a + rng.normal(0.0, 0.3 if k % 2 else 1.0, 3)
        if k % 7 == 0:  # ends on a face's plane: the region boundaries
            axis = int(rng.integers(3))
            a[axis] = b[axis] = half[axis] * rng.choice([-1.0, 1.0])
        ours = _segment_box_local(_vec(a), _vec(b), half)
        if ours > 0.0:
            apart += 1
            assert ours == _every_feature(_vec(a), _vec(b), half)  # the same float
    assert apart > 1500


def test_verifier_halfspace_and_oriented_box_match_the_shapes() -> None:
    rng = np.random.default_rng(8)
    box = BoxObstacle((0.1, 0.2, -0.1), (0.3, 0.2, 0.5), (0.8, 0.2, -0.4, 0.4))
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    wall = HalfspaceObstacle(_vec(n), 0.05)
    for _ in range(200):
        a = rng.uniform(-0.8, 0.8, 3)
        b = a + rng.normal(0.0, 0.3, 3)
        r = float(rng.uniform(0.0, 0.05))
        for shape in (box, wall):
            solver = float(shape.capsule_distance(a[None], b[None], np.array([r]))[0])
            assert _distance(_vec(a), _vec(b), r, shape) == pytest.approx(solver, abs=1e-12)


def test_a_box_lower_bound_never_exceeds_its_distance() -> None:
    rng = np.random.default_rng(12)
    box = _BoxFrame.of(BoxObstacle((0.1, 0.2, -0.1), (0.3, 0.2, 0.5), (0.8, 0.2, -0.4, 0.4)))
    tight = 0
    for k in range(3000):
        a = rng.uniform(-1.0, 1.0, 3)
        b = a + rng.normal(0.0, 0.02 if k % 3 == 0 else 0.4, 3)
        bound, value = box.lower_bound(_vec(a), _vec(b)), box.distance(_vec(a), _vec(b))
        assert bound <= value + 1e-15
        tight += value - bound < 0.01
    assert tight > 300  # short segments: a bound close enough to skip far boxes


def test_a_pose_clearance_is_the_smallest_distance_of_every_pair(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Skipping boxes by their bound gives the same float as measuring every pair."""
    rng = np.random.default_rng(13)
    obstacles = [
        BoxObstacle((0.5, 0.0, -0.05), (0.4, 0.9, 0.2)),
        BoxObstacle((0.1, 0.2, -0.1), (0.3, 0.2, 0.5), (0.8, 0.2, -0.4, 0.4)),
        BoxObstacle((-0.4, 0.5, 0.6), (0.1, 0.1, 0.1), (0.3, -0.5, 0.1, 0.8)),
        SphereObstacle((0.3, 0.0, 0.6), 0.05),
        HalfspaceObstacle((1.0, 0.0, 0.0), -0.35),
    ]
    poses = []
    for _ in range(300):
        ends = rng.uniform(-0.8, 0.8, (7, 3))
        radii = rng.uniform(0.0, 0.06, 6)
        poses.append([(_vec(ends[i]), _vec(ends[i + 1]), float(radii[i])) for i in range(6)])
    every = [min(_distance(a, b, r, o) for o in obstacles for a, b, r in p) for p in poses]
    measured = []
    distance = _BoxFrame.distance

    def counted(box: _BoxFrame, a: Vec, b: Vec) -> float:
        measured.append(1)
        return distance(box, a, b)

    monkeypatch.setattr(_BoxFrame, "distance", counted)
    clearance = CapsuleClearance(obstacles)
    assert [clearance.smallest(segments) for segments in poses] == every  # the same floats
    assert len(measured) < 0.8 * 300 * 6 * 3  # boxes were skipped
    assert CapsuleClearance([]).smallest(poses[0]) == np.inf
