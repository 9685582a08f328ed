"""coal's capsule distances from a mesh's hull in one batched call: the same values and witness
points as one placed query per capsule, point capsules and axes along x included."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

coal = pytest.importorskip("coal")
pytest.importorskip("trimesh")

from redres.spatial.meshes import (  # noqa: E402
    capsule_distances,
    convex_hull,
    load_mesh,
    signed_distance,  # noqa: E402
)
from redres.spatial.shapes.base import pose_matrix, z_to  # noqa: E402

FIXTURE = Path(__file__).resolve().parents[1] / "src" / "redres" / "scenarios" / "meshes"


def test_batched_capsule_distances_equal_one_query_per_capsule() -> None:
    rng = np.random.default_rng(21)
    vertices, faces = load_mesh(FIXTURE / "fixture.stl")
    hull = convex_hull(vertices, faces)
    pose = pose_matrix(z_to(rng.normal(size=3)), rng.uniform(-0.05, 0.05, 3))
    a = rng.uniform(-0.25, 0.25, (40, 3))
    b = a + rng.normal(0.0, 0.1, a.shape)
    b[0] = a[0]  # a ball
    b[1] = a[1] + (0.2, 0.0, 0.0)  # along x: the other helper axis
    a[2], b[2] = (-0.01, 0.0, 0.0), (0.01, 0.0, 0.0)  # through the hull
    r = rng.uniform(0.0, 0.04, 40)
    values, on_capsule, on_hull = capsule_distances(hull, pose, a, b, r)
    assert np.any(values < 0.0) and np.any(values > 0.0)
    for k in range(40):
        capsule = coal.Capsule(float(r[k]), float(np.linalg.norm(b[k] - a[k])))
        placed = pose_matrix(z_to(b[k] - a[k]), 0.5 * (a[k] + b[k]))
        distance, p1, p2 = signed_distance(capsule, placed, hull, pose)
        assert values[k] == pytest.approx(distance, abs=1e-12)
        if distance > 1e-9:  # witness points are unique when apart
            np.testing.assert_allclose(on_capsule[k], p1, atol=1e-10)
            np.testing.assert_allclose(on_hull[k], p2, atol=1e-10)
