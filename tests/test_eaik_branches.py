"""The EAIK branches of a batch of poses equal EAIK's own exact solutions pose by pose (in
its order, least-squares ones dropped, the locked joints put back), for a locked joint folded
into the tool (the Panda's last) and one that is not (a robot per locked value)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("eaik")

from redres.scenario.file import load_scenario  # noqa: E402
from redres.spatial.analytic_ik import MAX_BRANCHES, BranchSolver, _inverse  # noqa: E402
from redres.spatial.problem import build_spatial_problem  # noqa: E402


@pytest.mark.parametrize("locked", [6, 4])
def test_batched_branches_equal_eaik_pose_by_pose(locked: int) -> None:
    chain = build_spatial_problem(load_scenario("panda-circle")).spatial_chain
    solver = BranchSolver(chain, (locked,), "eaik")
    assert solver.backend == "eaik"
    rng = np.random.default_rng(31)
    lo, hi = chain.limits[:, 0], chain.limits[:, 1]
    q = rng.uniform(lo, hi, (40, chain.n_joints))
    values = np.round(rng.uniform(-2.0, 2.0, (40, 1)), 1)  # repeats: shared robots
    q[:, locked] = values[:, 0]
    rot, pos = chain.tip_transform(q)
    rot[:5] = np.eye(3)  # some poses out of reach: least-squares solutions only
    pos[:5] = (2.0, 0.0, 0.0)
    ours = solver._eaik(rot, pos, values)
    counts = []
    for k in range(40):
        robot = solver._robot(() if solver._fold else (float(values[k, 0]),))
        y_rot, y_pos = solver._tool(values[k : k + 1])
        yi_rot, yi_pos = _inverse(y_rot, y_pos)
        pose = np.eye(4)
        pose[:3, :3] = rot[k] @ yi_rot[0]
        pose[:3, 3] = pos[k] + rot[k] @ yi_pos[0]
        solution = robot.IK(pose)
        exact = np.asarray(solution.Q, dtype=float)[~np.asarray(solution.is_LS, dtype=bool)]
        exact = exact[:MAX_BRANCHES]
        expected = np.full((MAX_BRANCHES, chain.n_joints), np.nan)
        free = [j for j in range(chain.n_joints) if j != locked]
        if exact.size:
            if exact.shape[1] == chain.n_joints:
                expected[: exact.shape[0]] = exact
            else:
                expected[: exact.shape[0], free] = exact
                expected[: exact.shape[0], locked] = values[k, 0]
        np.testing.assert_array_equal(ours[k], expected)
        counts.append(exact.shape[0])
    assert min(counts) == 0 < max(counts)  # poses out of reach among the others
    if locked == 6:
        assert len(set(counts)) > 2  # poses with different numbers of branches
