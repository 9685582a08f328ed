"""The planar robot kind: an arm of revolute joints in the plane, circles as obstacles."""

from __future__ import annotations

from redres.core.kinds import RobotKind, register_kind
from redres.planar.clearance_report import clearance_summary
from redres.planar.ik import pose_ik
from redres.planar.problem import build_planar_problem
from redres.planar.reachability import reachable_poses
from redres.planar.scenario_file import parse_planar_scenario
from redres.planar.verify import verify_planar_trajectory

register_kind(
    RobotKind(
        name="planar",
        label="planar",
        parse=parse_planar_scenario,
        build_problem=build_planar_problem,
        verify=verify_planar_trajectory,
        pose_ik=pose_ik,
        reachable_poses=reachable_poses,
        drawing="redres.plots.planar_drawing",
        clearance_summary=clearance_summary,
    )
)
