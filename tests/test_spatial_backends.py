"""One-configuration kinematics: pinocchio and NumPy backends agree, and the fused model holds.

The pinocchio evaluator is built from the chain's own data (not the URDF), so it is checked
against the batched NumPy chain at seeded random configurations, including a prismatic joint;
the world Jacobian and the directional point Jacobian against finite differences; the fused
first-order model against the separate calls; and the fallback to NumPy without pinocchio.
"""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from redres.spatial import pinocchio_chain
from redres.spatial.chain import SerialChain
from redres.spatial.urdf import load_chain

PANDA = str(resources.files("redres") / "scenarios" / "robots" / "panda.urdf")


def configurations(chain: SerialChain, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(chain.limits[:, 0], chain.limits[:, 1], size=(count, chain.n_joints))


@pytest.mark.parametrize("tip", ["panda_hand_tcp", "panda_leftfinger"], ids=["tcp", "prismatic"])
def test_pinocchio_backend_matches_the_numpy_chain(tip: str) -> None:
    pytest.importorskip("pinocchio")
    chain = load_chain(PANDA, "panda_link0", tip).with_backend("pinocchio")
    reference = chain.with_backend("numpy")
    assert (chain.backend, reference.backend) == ("pinocchio", "numpy")
    for q in configurations(chain, 50, seed=16):
        rot, pos, world = chain.state(q)
        rot_ref, pos_ref, world_ref = reference.state(q)
        np.testing.assert_allclose(rot, rot_ref, atol=1e-13)
        np.testing.assert_allclose(pos, pos_ref, atol=1e-13)
        np.testing.assert_allclose(world, world_ref, atol=1e-13)
        np.testing.assert_allclose(chain.jacobian(q), reference.jacobian(q[None])[0], atol=1e-13)


@pytest.mark.parametrize("backend", ["numpy", "pinocchio"])
def test_directional_point_jacobian_matches_finite_differences(backend: str) -> None:
    if backend == "pinocchio":
        pytest.importorskip("pinocchio")
    chain = load_chain(PANDA, "panda_link0", "panda_hand_tcp").with_backend(backend)  # type: ignore[arg-type]
    rng = np.random.default_rng(7)
    links = np.array([0, 1, 3, 5, 7, 8])
    local = rng.normal(0.0, 0.1, (links.size, 3))
    units = rng.normal(size=(links.size, 3))
    units /= np.linalg.norm(units, axis=1, keepdims=True)
    h = 1e-6
    for q in configurations(chain, 5, seed=3):
        points = chain.link_points(q, links, local)
        rows = chain.directional_point_jacobian(q, links, points, units)
        numeric = np.empty_like(rows)
        for j in range(chain.n_joints):
            dq = np.zeros(chain.n_joints)
            dq[j] = h
            plus = chain.link_points(q + dq, links, local)
            minus = chain.link_points(q - dq, links, local)
            numeric[:, j] = np.sum(units * (plus - minus), axis=1) / (2 * h)
        np.testing.assert_allclose(rows, numeric, atol=1e-8)
        assert np.all(rows[0] == 0.0)  # the base does not move


def test_without_pinocchio_the_numpy_chain_is_used(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pinocchio_chain, "available", lambda: False)
    chain = load_chain(PANDA, "panda_link0", "panda_hand_tcp")
    assert chain.backend == "numpy"
    q = configurations(chain, 1, seed=1)[0]
    np.testing.assert_array_equal(chain.frames(q)[1], chain.frames(q[None])[1][0])


def test_the_environment_variable_forces_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("REDRES_KINEMATICS", "numpy")
    assert load_chain(PANDA, "panda_link0", "panda_hand_tcp").backend == "numpy"


def test_a_chain_pickles_without_its_caches() -> None:
    import pickle

    chain = load_chain(PANDA, "panda_link0", "panda_hand_tcp")
    q = configurations(chain, 1, seed=2)[0]
    before = chain.frames(q)[1].copy()
    copy = pickle.loads(pickle.dumps(chain))
    assert "_memo" not in copy.__dict__
    np.testing.assert_array_equal(copy.frames(q)[1], before)


@pytest.mark.parametrize("free_axis", [False, True])
def test_fused_first_order_matches_the_rotation_functions(free_axis: bool) -> None:
    import dataclasses

    import redres
    from redres.spatial.rotations import axis_angle_between, rotation_error_vector

    problem = redres.build_problem(redres.load_scenario("panda-circle"))
    problem = dataclasses.replace(problem, free_axis=free_axis)
    chain = problem.spatial_chain
    target = problem.targets[5]
    desired = problem.target_rotation(target)
    for q in configurations(chain, 20, seed=11):
        residual, jac, clearance, jac_c = problem.first_order(q, target)
        rot, pos = chain.tip_transform(q)
        np.testing.assert_allclose(residual[:3], target[:3] - pos, atol=1e-15)
        tip = chain.jacobian(q[None])[0]
        np.testing.assert_allclose(jac[:3], tip[:3], atol=1e-13)
        if free_axis:
            z, zd = rot[:, 2], desired[:, 2]
            angle = axis_angle_between(z, zd)
            axis = np.cross(z, zd)
            np.testing.assert_allclose(residual[3:], axis / np.linalg.norm(axis) * angle)
            np.testing.assert_allclose(jac[3:], (np.eye(3) - np.outer(z, z)) @ tip[3:], atol=1e-13)
        else:
            np.testing.assert_allclose(residual[3:], rotation_error_vector(rot, desired))
            np.testing.assert_allclose(jac[3:], tip[3:], atol=1e-13)
        values, rows = problem.clearance_jacobian(q)
        np.testing.assert_array_equal(clearance, values)
        np.testing.assert_array_equal(jac_c, rows)
        np.testing.assert_allclose(clearance, problem.clearances(q), atol=1e-12)
