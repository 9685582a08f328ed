"""A run's timed trajectory: what ``[timing]`` adds to a result folder, in one place.

:func:`finish_timing` is the runner's single hook: it times a verified trajectory
(:func:`redres.timing.parametrize.time_parametrize`), writes ``trajectory_timed.csv`` and
``trajectory.json`` and adds ``joint_names``, ``duration_s`` and ``timing`` to the summary.
``redres time DIR`` calls :func:`redres.timing.folder.time_result_folder` for an existing
folder.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from redres.core.robot import FloatArray
from redres.errors import RedresError
from redres.scenario.model import Scenario

if TYPE_CHECKING:
    from redres.runner import Run
    from redres.scenario.timing_spec import TimingSpec
    from redres.timing.parametrize import TimedTrajectory


def joint_names(scenario: Scenario) -> list[str]:
    """The URDF's joint names (base to tip), ``q1..qn`` for a planar arm."""
    names = getattr(scenario.robot, "joint_names", None)
    if names:
        return [str(name) for name in names]
    return [f"q{j + 1}" for j in range(scenario.robot.n_joints)]


def _limits(scenario: Scenario) -> FloatArray | None:
    limits = scenario.robot.joint_limits
    return None if limits is None else np.asarray(limits, dtype=float)


def tool_speed_function(scenario: Scenario) -> Callable[[FloatArray, FloatArray], FloatArray]:
    """``(q, dq) -> ‖J_v(q) dq‖``: the tool point's linear speed [m/s] (rows of q and dq)."""
    from redres.core.kinds import build_problem

    robot = build_problem(scenario).robot
    d = 3 if robot.task_dimension == 6 else 2  # planar poses are (x, y, phi)

    def speed(q: FloatArray, dq: FloatArray) -> FloatArray:
        jac = robot.jacobian(np.asarray(q, dtype=float))[..., :d, :]
        return np.asarray(np.linalg.norm((jac @ dq[..., None])[..., 0], axis=-1), dtype=float)

    return speed


def tool_position_function(scenario: Scenario) -> Callable[[FloatArray], FloatArray]:
    """``q -> p``: the tool point's position [m] for rows of configurations."""
    from redres.core.kinds import build_problem

    robot = build_problem(scenario).robot
    d = 3 if robot.task_dimension == 6 else 2

    def position(q: FloatArray) -> FloatArray:
        pose = robot.end_effector_pose(np.asarray(q, dtype=float))
        return np.asarray(pose[..., :d], dtype=float)

    return position


def time_trajectory(scenario: Scenario, trajectory: FloatArray) -> TimedTrajectory:
    """The timed trajectory of ``trajectory`` within the scenario's ``[timing]`` limits: the
    tool point held at ``tool_speed`` (:mod:`redres.timing.process_speed`) when it is set,
    else time-optimal (:mod:`redres.timing.parametrize`); with ``[robot] home``, from home and
    back (:mod:`redres.timing.home`)."""
    timed = _time_path(scenario, trajectory)
    if getattr(scenario.robot, "home", ()):  # a URDF arm's [robot] home
        from redres.timing.home import with_home

        timed = with_home(scenario, timed)
    return timed


def _time_path(scenario: Scenario, trajectory: FloatArray) -> TimedTrajectory:
    from redres.timing.parametrize import time_parametrize

    if scenario.timing is None:
        raise RedresError(f"{scenario.source}: timing: no [timing] table in the scenario")
    if scenario.timing.tool_speed is not None:
        from redres.timing.process_speed import hold_tool_speed_on_seam

        return hold_tool_speed_on_seam(
            trajectory,
            scenario.timing,
            _limits(scenario),
            tool_speed_function(scenario),
            tool_position_function(scenario),
            joint_names(scenario),
            scenario.seam,
        )
    speed = tool_speed_function(scenario) if scenario.timing.max_tool_speed is not None else None
    return time_parametrize(trajectory, scenario.timing, _limits(scenario), speed)


def timing_summary(spec: TimingSpec, timed: TimedTrajectory) -> dict[str, Any]:
    """What ``summary.json`` says about a trajectory timed within ``spec``."""
    return {
        "duration_s": timed.duration_s,
        "timing": {
            "toppra_duration_s": timed.toppra_duration_s,
            "time_stretch": timed.stretch,
            "interpolation": timed.interpolation,
            "samples": len(timed.time),
            "sample_period_s": spec.sample_period,
            "max_joint_velocity": list(spec.max_joint_velocity),
            "max_joint_velocity_source": spec.velocity_source,
            "max_joint_acceleration": list(spec.max_joint_acceleration),
            "max_tool_speed": spec.max_tool_speed,
            "pose_times_s": [float(t) for t in timed.pose_times],
            **timed.details,
        },
    }


def urscript_text(
    scenario: Scenario,
    time: FloatArray,
    q: FloatArray,
    dq: FloatArray,
    names: list[str] | None = None,
) -> str:
    """``trajectory.script`` (:mod:`redres.timing.urscript`) of the timed samples ``time`` [s],
    ``q`` [rad] and ``dq`` [rad/s] under the scenario's ``[timing]``; ``names``: the joints'
    (default :func:`joint_names`)."""
    from redres.timing.urscript import urscript_program

    spec = scenario.timing
    if spec is None:
        raise RedresError(f"{scenario.source}: timing: no [timing] table in the scenario")
    return urscript_program(
        scenario.name,
        joint_names(scenario) if names is None else names,
        time,
        q,
        dq,
        spec.sample_period,
        spec.max_joint_velocity,
        spec.max_joint_acceleration,
    )


def finish_timing(run: Run) -> tuple[Run, dict[str, bytes]]:
    """``run`` with ``joint_names`` in its summary and, with ``[timing]``, its timed files
    (``trajectory_timed.csv``, ``trajectory.json``: bytes by name, written with the run's other
    files, so an earlier run's timed files never stay beside a new trajectory).

    Only a verified success is timed (a controller must not be handed a path that misses a
    pose); otherwise ``duration_s`` is null and the summary says why.
    """
    from redres.timing.files import timed_files

    summary = {**run.summary, "joint_names": joint_names(run.scenario)}
    files: dict[str, bytes] = {}
    if run.scenario.timing is not None:
        if run.result.success and run.verification.ok:
            try:
                timed = time_trajectory(run.scenario, run.result.trajectory)
            except RedresError as error:
                why = {"error": str(error), **getattr(error, "details", {})}
                summary.update({"duration_s": None, "timing": why})
            else:
                names = joint_names(run.scenario)
                files = timed_files(names, timed.time, timed.q, timed.dq, timed.ddq)
                if run.scenario.timing.urscript:
                    from redres.timing.urscript import FILE_NAME

                    files[FILE_NAME] = urscript_text(
                        run.scenario, timed.time, timed.q, timed.dq
                    ).encode("utf-8")
                summary.update(timing_summary(run.scenario.timing, timed))
        else:
            reason = "not timed: the run did not meet every pose"
            summary.update({"duration_s": None, "timing": {"error": reason}})
    return dataclasses.replace(run, summary=summary), files
