r"""Proven lower bounds on the least total joint motion :math:`\sum_i \|\Delta q_i\|_1`.

A bound says how far a result can be from the best: no trajectory that meets the scenario can
move less, so ``gap = (total - bound) / total`` is at most how much better any method could do.
Two bounds are computed (each module docstring proves its own):

* :mod:`~redres.bounds.displacement`, for every arm: the tool must move from target to target,
  less the tolerances, and a joint moves it at most by its lever arm;
* :mod:`~redres.bounds.branch_and_bound`, for planar arms (closed-form self-motion): interval
  enclosures of the self-motion over cells of the redundant coordinates
  (:mod:`~redres.bounds.planar`), a shortest path over the boxes (:mod:`~redres.bounds.boxes`),
  cells halved along the cheapest paths until the gap or the time budget. It is run twice:
  with each pose's whole tolerance box in its cells (a bound of the scenario) and with exact
  tracking (a bound of the exact-tracking problem only, which is a *restriction* of the
  scenario: its bound says nothing of trajectories that use the tolerance).

The graph's layers are every ``stride``-th pose (and the last): for any trajectory,
:math:`\sum_i \|\Delta q_i\|_1 \ge \sum_k \|q_{i_{k}} - q_{i_{k-1}}\|_1` (triangle inequality),
so the poses in between may be left out; each layer costs the bound up to the width of its
boxes, and a stride above 1 trades that against the motion lost where a joint turns back
inside a window.

What no bound uses: clearance and the step box (leaving constraints out only adds
trajectories, so the bound stays a bound of the constrained problem).
"""

from __future__ import annotations

import math
import time
from typing import Any, cast

import numpy as np

from redres.core.problem import Problem
from redres.planar.problem import PlanarProblem
from redres.verify.verdict import SLACK

SCENARIO = "the scenario (every pose within its tolerance; the step box left out)"
EXACT = "exact tracking only (every pose met exactly): not a bound of the scenario's tolerance"
DISPLACEMENT_LEFT_OUT = "clearance, joint limits, the step box and the redundancy left out"
"""What the displacement bound's relaxation drops (each only adds trajectories)."""


AUTO_LAYERS_EXACT = 10
"""Layers of the exact-tracking bound's graph with ``stride = 0`` on a path of up to
:data:`AUTO_POSES` poses."""
AUTO_LAYERS = 7
"""Layers of the tolerance bound's graph with ``stride = 0`` on a path of up to
:data:`AUTO_POSES` poses: its boxes hold part of the tolerance band, so each layer costs more
than with exact tracking (paper-circle, 50 s: gap 5.7 % with 6 layers, 3.1 % with 7, 3.5 %
with 8, 4.7 % with 10)."""
AUTO_POSES = 120
"""Poses up to which ``stride = 0`` keeps the layers' count; a longer path keeps their
spacing, ``ceil(AUTO_POSES / layers)`` poses a layer (18 with the tolerance, 12 exact), so
the layers, a round's work and the bound's budget all grow in proportion to the poses. A
fixed count would space the layers ever wider: on paper-circle run four times (480 poses)
7 layers are 69 poses (0.57 turns) apart, the joints turn back between them, and the bound
is 22.5 rad, below the displacement bound (25.1) and 62 % under the total (59.6)."""


def gap(total: float | None, bound: float | None) -> float | None:
    """``(total - bound) / total``, or ``None`` without both (or with a zero total)."""
    if total is None or bound is None or not math.isfinite(total) or total <= 0.0:
        return None
    return (total - bound) / total


def auto_stride(n_poses: int, exact: bool) -> int:
    """Poses per layer with ``stride = 0``: :data:`AUTO_LAYERS` (:data:`AUTO_LAYERS_EXACT`)
    layers up to :data:`AUTO_POSES` poses, their spacing there on a longer path."""
    layers = AUTO_LAYERS_EXACT if exact else AUTO_LAYERS
    return math.ceil(min(n_poses, AUTO_POSES) / layers)


def strided_poses(n_poses: int, stride: int) -> np.ndarray:
    """0-based poses of the bound's layers: every ``stride``-th and the last."""
    poses = np.arange(stride - 1, n_poses, stride)
    if poses.size == 0 or poses[-1] != n_poses - 1:
        poses = np.append(poses, n_poses - 1)
    return poses


def planar_branch_and_bound(
    problem: PlanarProblem,
    upper: float,
    exact: bool,
    gap_target: float,
    budget_s: float,
    stride: int = 0,
    cells_per_turn: int = 2048,
    work: float = math.inf,
) -> dict[str, Any]:
    """The branch-and-bound bound of a planar arm (module docstring), as a summary block.

    Args:
        problem: the planar problem (n >= 4 joints).
        upper: a feasible total [rad] of the same problem (the gap's reference).
        exact: bound the exact-tracking problem (True) or the tolerance problem (False).
        gap_target: stop once (upper − bound) / upper is at most this.
        budget_s: time budget [s].
        stride: poses per edge of the graph (module docstring); 0 picks it from the number
            of poses (:data:`AUTO_LAYERS`, :data:`AUTO_LAYERS_EXACT`).
        cells_per_turn: initial cells per turn of each redundant coordinate and branch.
        work: work budget, box-to-box distances
            (:func:`~redres.bounds.branch_and_bound.refine_bound`).
    """
    from redres.bounds import planar as bp
    from redres.bounds.branch_and_bound import initial_cells, refine_bound

    robot = problem.robot
    assert isinstance(robot, bp.PlanarRobot)
    start = np.asarray(problem.initial_joints, dtype=float)
    wraps = bp.wrapping(robot)
    if stride == 0:
        # Few layers: each costs the bound its boxes' widths, which the tolerance keeps wide.
        stride = auto_stride(problem.n_poses, exact)
    poses = strided_poses(problem.n_poses, stride)
    half = np.full(3, SLACK) if exact else np.asarray(problem.tolerance, dtype=float) + SLACK
    lo, hi = bp.pose_boxes(problem.targets[poses], half)
    clearance = _clearance(problem)
    r = robot.n_joints - 3

    def enclose(i: int, branch: np.ndarray, c_lo: np.ndarray, c_hi: np.ndarray) -> bp.Enclosure:
        # a cell's coordinates: the r redundant joints, then its box of poses (x, y, phi)
        box = (c_lo[:, r:], c_hi[:, r:])
        return bp.enclose(
            robot, branch, (c_lo[:, :r], c_hi[:, :r]), box, wraps, clearance, mean_value=True
        )

    ranges = bp.coordinate_ranges(robot, start, wraps)
    per = max(2, round(cells_per_turn ** (1.0 / r)))
    boxes = [np.vstack([ranges, np.stack([lo[i], hi[i]], axis=1)]) for i in range(poses.size)]
    counts = np.array([per] * r + [1, 1, 1])
    # Halving picks the widest coordinate in joint-motion terms: a pose's position moves the
    # joints by about its change over the arm's shortest link [rad/m], its angle one to one.
    scale = np.concatenate([np.ones(r), np.full(2, 1.0 / float(np.min(robot.link_lengths))), [1.0]])
    cells = initial_cells(boxes, counts)
    outcome = refine_bound(
        start, cells, enclose, wraps, upper, gap_target, budget_s, scale=scale, max_work=work
    )
    # The verifier accepts a first row within SLACK of the initial joints per joint.
    bound = max(0.0, outcome.bound - problem.n_joints * SLACK)
    return {
        "lower_bound_l1": bound,
        "bounds": EXACT if exact else SCENARIO,
        "method": "interval branch-and-bound over the redundant coordinates",
        "clearance": (
            "left out"
            if clearance is None
            else "control points against circles: cells proven too close are dropped"
            + ("; whole links left out" if problem.clearance_links else "")
        ),
        "upper_bound_l1": upper,
        "gap": gap(upper, bound),
        "stopped": outcome.stopped,
        "rounds": outcome.rounds,
        "cells": outcome.cells,
        "layers": int(poses.size),
        "work": outcome.work,
        "time_s": outcome.seconds,
    }


def _clearance(problem: PlanarProblem) -> Any:
    """The control-point clearance the enclosures can prune with, or ``None`` (no obstacle,
    no control point, or an obstacle that is not a circle: then clearance is left out)."""
    from redres.bounds.planar import Clearance

    circles = problem.packed_circles()
    if not problem.obstacles or circles is None or problem.control_points.shape[0] == 0:
        return None
    return Clearance(
        np.asarray(problem.control_points, dtype=float),
        circles[0],
        circles[1],
        problem.min_distance - SLACK,
    )


def lower_bound_info(
    problem: Problem,
    total: float,
    gap_target: float,
    budget_s: float,
    exact_total: float | None = None,
    stride: int = 0,
    cells_per_turn: int = 2048,
    work: float = math.inf,
) -> dict[str, Any]:
    """The ``lower_bound`` block of a result's info: the best proven bound of the scenario,
    how it was found, and (planar, with a budget) the exact-tracking problem's own bound.

    Args:
        problem: the problem solved.
        total: the method's Σ|Δq| [rad], a feasible total of the scenario.
        gap_target: the branch-and-bound's target gap.
        budget_s: the branch-and-bound's time budget [s] (``inf``: none), split between the
            two problems; 0 runs the displacement bound only.
        exact_total: a feasible exact-tracking total [rad] (planar), for that problem's bound.
        stride, cells_per_turn: as :func:`planar_branch_and_bound`.
        work: the branch-and-bound's work budget (box-to-box distances, the same on every
            machine), split as the time; 0 runs the displacement bound only.
    """
    from redres.bounds.displacement import displacement_bound

    clock = time.perf_counter()
    fallback = max(0.0, displacement_bound(problem) - problem.n_joints * SLACK)  # (as above)
    info: dict[str, Any] = {
        "lower_bound_l1": fallback,
        "bounds": SCENARIO,
        "method": "tool displacement over lever arm, windows of poses, tolerances subtracted",
        "relaxation": DISPLACEMENT_LEFT_OUT,
        "displacement_bound_l1": fallback,
    }
    # the planar kind's closed form, with a redundant coordinate (n >= 4)
    planar = problem.kind == "planar" and problem.n_joints >= 4
    if budget_s > 0.0 and work > 0.0 and planar:
        problem = cast(PlanarProblem, problem)
        spent = 0
        if exact_total is not None:
            # exact tracking first: it meets its gap soonest, and leaves the rest of the budget
            info["exact_tracking"] = exact = planar_branch_and_bound(
                problem,
                exact_total,
                True,
                gap_target,
                0.5 * budget_s,
                stride,
                cells_per_turn,
                0.5 * work,
            )
            spent = exact["work"]
        rest = budget_s - (time.perf_counter() - clock)
        tolerant = planar_branch_and_bound(
            problem, total, False, gap_target, max(rest, 0.0), stride, cells_per_turn, work - spent
        )
        info["branch_and_bound"] = tolerant
        if tolerant["lower_bound_l1"] > fallback:
            info["lower_bound_l1"] = tolerant["lower_bound_l1"]
            info["method"] = tolerant["method"]
            info["relaxation"] = "the step box left out; clearance: " + tolerant["clearance"]
        else:
            # The budget was spent for nothing: the summary says so, not only the numbers.
            info["note"] = (
                f"the branch-and-bound ended at {tolerant['lower_bound_l1']:.4f} rad"
                f" ({tolerant['stopped']}, {tolerant['rounds']} rounds, {tolerant['layers']}"
                f" layers), not above the displacement bound {fallback:.4f} rad, which is"
                " reported"
            )
    elif budget_s > 0.0 and work > 0.0:
        info["branch_and_bound"] = "not run: it needs a planar arm's closed-form self-motion"
    info["target_gap"] = gap_target
    info["work_budget"] = work if math.isfinite(work) else None
    info["time_budget_s"] = budget_s if math.isfinite(budget_s) else None
    info["gap"] = gap(total, info["lower_bound_l1"])
    info["met"] = info["gap"] is not None and info["gap"] <= gap_target
    info["time_s"] = time.perf_counter() - clock
    return info


def summary_fields(method: str, info: dict[str, Any], total: float) -> dict[str, Any]:
    """``lower_bound_l1``, ``gap`` and ``lower_bound`` of ``summary.json``: the bound a
    method's info holds, against the verified total, or ``None`` and why not."""
    block = info.get("lower_bound") if isinstance(info, dict) else None
    if not isinstance(block, dict):
        reason = f"method {method!r} computes no lower bound (dynamic_programming does)"
        return {"lower_bound_l1": None, "gap": None, "lower_bound": {"reason": reason}}
    bound = block.get("lower_bound_l1")
    return {"lower_bound_l1": bound, "gap": gap(total, bound), "lower_bound": block}
