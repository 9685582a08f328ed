"""``summary.json``: the figures of a run, computed by the independent verifier."""

from __future__ import annotations

import math
from typing import Any

from redres.bounds import summary_fields
from redres.core.kinds import kind_of
from redres.core.result import Result
from redres.scenario.model import Scenario
from redres.verify import Verification


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _weld_angles(verification: Verification) -> dict[str, float]:
    """``max_travel_angle_deg``, ``max_work_angle_deg`` (and ``max_twist_angle_deg`` where the
    twist is bounded) where the verifier measured them; nothing otherwise."""
    figures = {
        "max_travel_angle_deg": verification.max_travel_angle_rad,
        "max_work_angle_deg": verification.max_work_angle_rad,
        "max_twist_angle_deg": verification.max_twist_angle_rad,
    }
    return {key: math.degrees(value) for key, value in figures.items() if value is not None}


def summary_dict(
    scenario: Scenario, result: Result, verification: Verification, options: dict[str, Any]
) -> dict[str, Any]:
    """The summary of a run. Errors and clearance come from the verification, not the solver."""
    return {
        "scenario": scenario.name,
        "method": result.method,
        "success": result.success,
        "status": result.status.value,
        "message": result.message,
        "poses": scenario.n_poses,
        "solved_poses": result.solved_poses,
        "failed_pose": result.failed_pose,
        "unmet_poses": [r.pose for r in result.steps if not r.met],
        "total_displacement_l1": result.total_displacement_l1,
        "total_displacement_l2": result.total_displacement_l2,
        # the proven least Σ|Δq| of any trajectory, and how far this one is from it
        **summary_fields(result.method, result.info, result.total_displacement_l1),
        "max_position_error_m": verification.max_position_error_m,
        "max_orientation_error_deg": math.degrees(verification.max_orientation_error_rad),
        # a welder's angles (travel_angle_deg, work_angle_deg): the verifier's largest ones
        **_weld_angles(verification),
        "min_clearance_m": _finite_or_none(verification.min_clearance_m),
        # planar: what kept d0, where the minimum is, and the whole links' own minimum
        **kind_of(scenario).clearance_summary(scenario, result.trajectory),
        "max_step_box_ratio": verification.max_step_ratio,
        # from the run's plan: whether the step box was imposed, and so checked
        "step_box_imposed": None if result.plan is None else result.plan.imposes_step_box,
        "function_evaluations": result.function_evaluations,
        "wall_time_s": result.wall_time_s,
        "verified": verification.ok,
        "verification_failures": list(verification.failures[:20]),
        "seed": scenario.seed,
        "options": options,
        "info": result.info,
    }
