"""The compiled broad phase of the collision model: its capsule bounds equal the NumPy ones
(the shapes' ``broad_phase_distance`` and the segment distance) and stay below the distances
they bound, for every obstacle kind and for link pairs, parallel and point segments included."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")

from redres.spatial import broad_phase  # noqa: E402
from redres.spatial.distances import segment_segment_distance  # noqa: E402
from redres.spatial.shapes import (  # noqa: E402
    BoxObstacle,
    CapsuleObstacle,
    CylinderObstacle,
    HalfspaceObstacle,
    SphereObstacle,
)

FIXTURE = Path(__file__).resolve().parents[1] / "src" / "redres" / "scenarios" / "meshes"
FIXTURE = FIXTURE / "fixture.stl"


def _quaternion(rng: np.random.Generator) -> tuple[float, float, float, float]:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def _capsules(rng: np.random.Generator, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = rng.uniform(-0.5, 0.5, (k, 3))
    b = a + rng.normal(0.0, 0.2, (k, 3))
    b[: k // 8] = a[: k // 8]  # point segments (balls)
    b[k // 8 : k // 4] = a[k // 8 : k // 4] + 0.3 * np.array([0.0, 0.0, 1.0])  # parallel ones
    return a, b, rng.uniform(0.0, 0.06, k)


def _kernel_bounds(shapes, a, b, r, self_pairs=()):  # type: ignore[no-untyped-def]
    """The kernel's bounds of capsules on one identity frame against every shape (one pair
    per capsule and shape), then the given link pairs."""
    kernel = broad_phase.kernels()
    assert kernel is not None
    k = a.shape[0]
    primitives, ranges = [], []
    for shape in shapes:
        own = shape.bounding_primitives()
        ranges.append((len(primitives), len(primitives) + len(own)))
        primitives.extend(own)
    codes, rows = broad_phase.primitive_table(tuple(primitives))
    first = [e for _ in shapes for e in range(k)] + [i for i, _ in self_pairs]
    second = [-1] * (k * len(shapes)) + [j for _, j in self_pairs]
    start = [ranges[s][0] for s in range(len(shapes)) for _ in range(k)] + [0] * len(self_pairs)
    stop = [ranges[s][1] for s in range(len(shapes)) for _ in range(k)] + [0] * len(self_pairs)
    out = np.full((1, len(first)), np.nan)
    kernel["capsules"](
        np.eye(3)[None, None],
        np.zeros((1, 1, 3)),
        np.zeros(k, dtype=np.int64),
        np.ascontiguousarray(a),
        np.ascontiguousarray(b),
        np.ascontiguousarray(r),
        np.array(first, dtype=np.int64),
        np.array(second, dtype=np.int64),
        np.array(start, dtype=np.int64),
        np.array(stop, dtype=np.int64),
        codes,
        rows,
        out,
    )
    by_shape = out[0, : k * len(shapes)].reshape(len(shapes), k)
    return by_shape, out[0, k * len(shapes) :]


def _shapes(rng: np.random.Generator) -> list:  # type: ignore[type-arg]
    return [
        SphereObstacle((0.1, -0.2, 0.05), 0.12),
        CapsuleObstacle((-0.2, 0.1, 0.0), (0.1, 0.3, 0.2), 0.05),
        CylinderObstacle((0.05, -0.02, 0.1), 0.12, 0.3, _quaternion(rng)),
        BoxObstacle((0.0, 0.1, -0.1), (0.3, 0.1, 0.2), _quaternion(rng)),
        HalfspaceObstacle((0.0, 0.6, 0.8), -0.1),
    ]


def test_obstacle_bounds_equal_the_shapes_numpy_bounds_and_hold() -> None:
    rng = np.random.default_rng(11)
    shapes = _shapes(rng)
    a, b, r = _capsules(rng, 400)
    compiled, _ = _kernel_bounds(shapes, a, b, r)
    for shape, bound in zip(shapes, compiled, strict=True):
        np.testing.assert_allclose(bound, shape.broad_phase_distance(a, b, r), atol=1e-12)
        assert np.all(bound <= shape.capsule_distance(a, b, r) + 1e-12), shape.kind
        assert np.any(bound > 0.0) and np.any(bound < 0.0)  # far and overlapping capsules


def test_link_pair_bounds_equal_the_segment_distance_minus_the_radii() -> None:
    rng = np.random.default_rng(12)
    a, b, r = _capsules(rng, 64)
    pairs = [(i, j) for i in range(64) for j in range(i + 1, 64) if (i + j) % 3 == 0]
    pairs += [(0, 0), (40, 40)]  # a segment against itself: distance 0
    _, compiled = _kernel_bounds([], a, b, r, pairs)
    i, j = np.array(pairs).T
    reference = segment_segment_distance(a[i], b[i], a[j], b[j]) - r[i] - r[j]
    np.testing.assert_allclose(compiled, reference, atol=1e-12)


def test_a_mesh_is_bounded_by_its_box_and_its_ball() -> None:
    """The fixture's box bound is the larger one somewhere (a ring: flat), the ball's
    elsewhere; their maximum stays below the distance from the mesh's hull (coal) where the
    capsule is apart from the hull."""
    pytest.importorskip("coal")
    pytest.importorskip("trimesh")
    from redres.spatial.meshes import load_mesh
    from redres.spatial.shapes import MeshObstacle

    rng = np.random.default_rng(13)
    vertices, faces = load_mesh(FIXTURE)
    mesh = MeshObstacle(
        str(FIXTURE), (0.02, -0.01, 0.03), _quaternion(rng), (1.0, 1.5, 1.0), vertices, faces
    )
    a, b, r = _capsules(rng, 200)
    a, b = 0.4 * a, 0.4 * b
    center, ball = mesh.bounding_sphere()
    from redres.spatial.distances import capsule_sphere_distance

    round_bound = capsule_sphere_distance(a, b, r, center, ball)
    box_bound = mesh.bounding_box().broad_phase_distance(a, b, r)
    bound = mesh.broad_phase_distance(a, b, r)
    np.testing.assert_array_equal(bound, np.maximum(round_bound, box_bound))
    assert np.any(box_bound > round_bound + 1e-3) and np.any(round_bound > box_bound + 1e-3)
    compiled, _ = _kernel_bounds([mesh], a, b, r)
    np.testing.assert_allclose(compiled[0], bound, atol=1e-12)
    # A bound only decides where it is positive (caps are): there it holds the distance. (A
    # capsule deep in the hull may lie deeper than the box's depth: coal's penetration depth
    # is the translation that separates the two, which grows with the capsule's length.)
    hull = mesh.capsule_distance(a, b, r)
    apart = bound > 0.0
    assert apart.sum() > 50
    assert np.all(bound[apart] <= hull[apart] + 1e-9)


def test_the_cells_batch_is_the_same_with_and_without_the_compiled_bounds(monkeypatch) -> None:
    """ur5-cell (hulls, 40 pairs): the compiled and the NumPy bounds agree, and so do the
    clearances of a batch, which both leave to coal below the cap."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("coal")
    from redres.scenario.file import load_scenario
    from redres.spatial.problem import build_spatial_problem

    problem = build_spatial_problem(load_scenario("ur5-cell"))
    model = problem.collision
    assert model is not None
    rng = np.random.default_rng(14)
    q0 = np.asarray(problem.initial_joints)
    qs = q0 + rng.uniform(-0.6, 0.6, (64, q0.size))
    rot, pos = problem.spatial_chain.frames(qs)
    compiled = model.lower_bounds(rot, pos)
    values = model.clearances(qs)
    monkeypatch.setattr(broad_phase, "USE_COMPILED", False)
    np.testing.assert_allclose(compiled, model.lower_bounds(rot, pos), atol=1e-12)
    np.testing.assert_array_equal(values, model.clearances(qs))
    assert 0 < np.count_nonzero(compiled < model.caps) < compiled.size


def test_the_elements_points_tighten_the_bounds_and_hold() -> None:
    """ur5-cell (hulls): the second bounds, from the hulls' vertices, leave fewer pairs to coal
    than the capsules, and never exceed the distance they bound where they are positive."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("coal")
    from redres.scenario.file import builtin_text, parse_scenario
    from redres.spatial.problem import build_spatial_problem

    text = builtin_text("ur5-cell")
    problem = build_spatial_problem(parse_scenario(text, source="<ur5-cell>"))
    model = problem.collision
    assert model is not None
    margin = text.replace("[clearance]\n", "[clearance]\nbroad_phase_margin = 100\n")
    wide = build_spatial_problem(parse_scenario(margin, source="<ur5-cell, no cap>"))
    rng = np.random.default_rng(15)
    q0 = np.asarray(problem.initial_joints)
    qs = q0 + rng.uniform(-0.2, 0.2, (48, q0.size))
    rot, pos = problem.spatial_chain.frames(qs)
    rows, pairs = np.nonzero(model.lower_bounds(rot, pos) < model.caps)
    tight = model._bounds.tighter(rot, pos, rows, pairs)
    exact = wide.clearances(qs)[rows, pairs]  # every pair's coal distance (cap 100 m up)
    apart = tight > 0.0
    assert apart.sum() > 20
    assert np.all(tight[apart] <= exact[apart] + 1e-9)
    assert np.count_nonzero(tight < model.caps[pairs]) < 0.9 * rows.size


def test_a_shape_without_primitives_keeps_its_numpy_bound() -> None:
    """An obstacle that gives no bounding primitives (a shape from elsewhere): its pairs take
    the shape's own ``broad_phase_distance``, the others the compiled loop."""
    from redres.spatial.broad_phase import CapsuleBounds
    from redres.spatial.collision_pairs import CollisionPair

    class Bare:  # a ball that only offers the NumPy bound
        kind = "bare"
        name = "bare"
        ball = SphereObstacle((0.1, 0.0, 0.2), 0.1)

        def broad_phase_distance(self, a, b, radius):  # type: ignore[no-untyped-def]
            return self.ball.broad_phase_distance(a, b, radius)

    rng = np.random.default_rng(16)
    shapes = (Bare(), BoxObstacle((0.0, 0.1, -0.1), (0.3, 0.1, 0.2), _quaternion(rng)))
    pairs = tuple(CollisionPair(e, o, True, 0.02, f"{e}-{o}") for e in range(3) for o in (0, 1))
    pairs += (CollisionPair(0, 2, False, 0.01, "0-2"),)
    a, b, r = _capsules(rng, 3)
    bounds = CapsuleBounds(np.zeros(3, dtype=np.int64), a, b, r, pairs, shapes)  # type: ignore[arg-type]
    rot = np.tile(np.eye(3), (5, 1, 1, 1))
    pos = rng.normal(0.0, 0.1, (5, 1, 3))
    compiled = bounds(rot, pos)
    numpy_bounds = bounds.numpy_bounds(rot, pos, np.arange(2))
    assert np.all(np.isfinite(compiled))
    np.testing.assert_allclose(compiled, numpy_bounds, atol=1e-12)
