r"""A set process speed: the tool point held at ``[timing] tool_speed`` from the first pose to
the last, for welding, gluing and spraying (no toppra needed).

**The seam.** The joint path through poses 1..N is the interpolant of
:mod:`redres.timing.parametrize` (:func:`~redres.timing.parametrize.interpolate_path`, chord
length :math:`s` in joint space). The tool point's speed per unit of :math:`s` is
:math:`\sigma(s) = \lVert J_v(q(s))\,q'(s) \rVert` [m/rad]; holding the tool speed
:math:`v` means :math:`\dot s = v / \sigma(s)`, so

.. math::
    t(s) = \int \frac{\sigma}{v}\,ds, \qquad
    \ddot s = \dot s \frac{d\dot s}{ds} = -\frac{v^2 \sigma'}{\sigma^3}, \qquad
    \dot q = q'\dot s, \qquad \ddot q = q''\dot s^2 + q'\ddot s .

:math:`\sigma` is evaluated exactly on ``DENSE`` points per segment and interpolated by a cubic
spline; :math:`t(s)` is that spline's antiderivative divided by :math:`v`, inverted at the
sample times by Newton's method, so the tool moves at :math:`v` to the spline's accuracy
(measured from forward kinematics by finite differences of the samples and reported as
``tool_speed_error``; a figure above ``SPEED_TOLERANCE`` is an error, not a result).

**Feasibility.** :math:`\dot q` scales with :math:`v` and :math:`\ddot q` with :math:`v^2`, so
the largest speed the joint limits allow at a point is
:math:`v^*(s) = \min_j \min\big(\dot q_{max,j}\,\sigma / |q'_j|,\ v\sqrt{\ddot q_{max,j} /
|\ddot q_j|}\big)`, checked on the dense points and at every output sample. Where
:math:`v > v^*` the timing is refused (:class:`ToolSpeedError`) naming the first pose, the
joint and the largest feasible speed there, and on the whole path.

**Ramps.** Before pose 1 the arm runs up along the path's tangent line
:math:`q(s_0) + (s - s_0)\,q'(s_0)`, from rest to the seam's :math:`\dot s_0` at the
largest constant :math:`\ddot s` the joints' acceleration limits allow
(:math:`\min_j \ddot q_{max,j} / |q'_j(s_0)|`), and runs out after pose N the same way to
rest. The trajectory starts at the run's first configuration (row 0 of ``trajectory.csv``) and
reaches the run-up's start by a straight rest-to-rest joint move (trapezoidal in its length,
within the velocity and acceleration limits).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from redres.core.robot import FloatArray
from redres.errors import RedresError
from redres.scenario.timing_spec import TimingSpec
from redres.timing.parametrize import TimedTrajectory, interpolate_path, sample_times

DENSE = 32  # exact tool-speed evaluations per path segment
SPEED_TOLERANCE = 0.01  # relative: the held speed's stated accuracy
NEWTON_STEPS = 4
STILL = 1e-9  # [m/rad]: a tool point slower than this per unit of joint motion stands still

Evaluator = Callable[[FloatArray], tuple[FloatArray, FloatArray, FloatArray]]


class ToolSpeedError(RedresError):
    """The arm cannot hold ``tool_speed`` (or the path gives it nothing to hold)."""

    def __init__(self, message: str, details: dict[str, Any] | None = None) -> None:
        super().__init__(message)
        self.details = details or {}


@dataclass(frozen=True)
class _Segment:
    duration: float
    at: Evaluator  # local times (m,) -> q, dq, ddq (m, n)


def line_move(start: FloatArray, end: FloatArray, spec: TimingSpec) -> _Segment:
    """A rest-to-rest straight joint move: trapezoidal (or triangular) in its length."""
    delta = end - start
    length = float(np.linalg.norm(delta))
    unit = delta / length
    moving = np.abs(unit) > 0
    vel = float(np.min(np.asarray(spec.max_joint_velocity)[moving] / np.abs(unit[moving])))
    acc = float(np.min(np.asarray(spec.max_joint_acceleration)[moving] / np.abs(unit[moving])))
    if length < vel**2 / acc:  # never reaches the cruise speed
        vel = float(np.sqrt(length * acc))
    t_acc = vel / acc
    duration = 2 * t_acc + (length - vel * t_acc) / vel

    def at(t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        t = np.clip(t, 0.0, duration)
        back = duration - t
        s = np.where(
            t < t_acc,
            0.5 * acc * t**2,
            np.where(
                back < t_acc, length - 0.5 * acc * back**2, 0.5 * acc * t_acc**2 + vel * (t - t_acc)
            ),
        )
        sd = np.where(t < t_acc, acc * t, np.where(back < t_acc, acc * back, vel))
        sdd = np.where(t < t_acc, acc, np.where(back < t_acc, -acc, 0.0))
        return start + s[:, None] * unit, sd[:, None] * unit, sdd[:, None] * unit

    return _Segment(duration, at)


def _ramp(q0: FloatArray, tangent: FloatArray, sd: float, spec: TimingSpec, up: bool) -> _Segment:
    """Along ``q0 + u·tangent``: from rest to ``sd`` ending at u = 0 (``up``), or from ``sd``
    at u = 0 to rest, at the largest constant ü the acceleration limits allow."""
    moving = np.abs(tangent) > 0
    acc = float(np.min(np.asarray(spec.max_joint_acceleration)[moving] / np.abs(tangent[moving])))
    duration = sd / acc

    def at(t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        t = np.clip(t, 0.0, duration)
        if up:
            u, ud, udd = 0.5 * acc * t**2 - 0.5 * sd * duration, acc * t, np.full_like(t, acc)
        else:
            u, ud, udd = sd * t - 0.5 * acc * t**2, sd - acc * t, np.full_like(t, -acc)
        return q0 + u[:, None] * tangent, ud[:, None] * tangent, udd[:, None] * tangent

    return _Segment(duration, at)


def _feasible_speed(
    d1: FloatArray,
    d2: FloatArray,
    sigma: FloatArray,
    dsigma: FloatArray,
    v: float,
    spec: TimingSpec,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:math:`v^*` at each point, the joint that sets it and whether velocity (0) or
    acceleration (1) does (module docstring)."""
    sd = v / sigma
    sdd = -(v**2) * dsigma / sigma**3
    ddq = d2 * (sd**2)[:, None] + d1 * sdd[:, None]
    vel_max = np.asarray(spec.max_joint_velocity)
    acc_max = np.asarray(spec.max_joint_acceleration)
    with np.errstate(divide="ignore"):
        by_velocity = np.where(np.abs(d1) > 0, vel_max * sigma[:, None] / np.abs(d1), np.inf)
        by_acceleration = np.where(np.abs(ddq) > 0, v * np.sqrt(acc_max / np.abs(ddq)), np.inf)
    both = np.stack([by_velocity, by_acceleration], axis=-1)  # (m, n, 2)
    flat = both.reshape(len(sigma), -1)
    best = np.argmin(flat, axis=1)
    return flat[np.arange(len(sigma)), best], best // 2, best % 2


def _check_feasible(
    s_check: FloatArray, path: Any, sigma: Any, v: float, spec: TimingSpec, names: list[str]
) -> dict[str, Any]:
    """The largest feasible speed at the points ``s_check`` of the seam; raises
    :class:`ToolSpeedError` naming the first pose, the joint and the feasible speed where
    ``v`` exceeds it."""
    knots = path.knots
    first_pose = np.searchsorted(path.row_knot, np.arange(len(knots)))  # seam row of each knot
    s_check = np.sort(s_check, kind="stable")
    feasible, joint, kind = _feasible_speed(
        path(s_check, 1), path(s_check, 2), sigma(s_check), sigma(s_check, 1), v, spec
    )
    details: dict[str, Any] = {
        "tool_speed": v,
        "largest_feasible_tool_speed": float(np.min(feasible)),
    }
    short = feasible < v * (1 - 1e-9)
    if np.any(short):
        k = int(np.argmax(short))
        last = len(knots) - 2
        segment = int(np.clip(np.searchsorted(knots, s_check[k], side="right") - 1, 0, last))
        pose = int(first_pose[segment]) + 1
        inside = (s_check >= knots[segment]) & (s_check <= knots[segment + 1])
        there = float(np.min(feasible[inside]))
        name = names[int(joint[k])]
        limit = ("velocity", "acceleration")[int(kind[k])]
        details.update({"pose": pose, "joint": name, "limit": limit, "feasible_there": there})
        raise ToolSpeedError(
            f"timing.tool_speed = {v} m/s: not feasible from pose {pose} on: {name} would "
            f"exceed its {limit} limit; the largest feasible speed there is {there:.6g} m/s "
            f"(on the whole path {details['largest_feasible_tool_speed']:.6g} m/s)",
            details,
        )
    return details


def hold_tool_speed(
    trajectory: FloatArray,
    spec: TimingSpec,
    limits: FloatArray | None,
    tool_speed: Callable[[FloatArray, FloatArray], FloatArray],
    tool_position: Callable[[FloatArray], FloatArray],
    joint_names: Sequence[str],
) -> TimedTrajectory:
    """The timed trajectory holding ``spec.tool_speed`` [m/s] from pose 1 to pose N.

    Args:
        trajectory: row 0 the configuration before pose 1, rows 1..N the poses [rad].
        spec: the joint limits, the sample period and the speed.
        limits: joint position limits ``(n, 2)`` (the interpolant and the ramps stay inside).
        tool_speed: ``(q, dq) -> ‖J_v(q) dq‖`` [m/s] for rows.
        tool_position: ``q -> p`` tool point positions [m] for rows (the speed check).
        joint_names: for messages.

    Raises:
        ToolSpeedError: the arm cannot keep the speed (which pose, which joint, how fast it
            can go), or the tool point does not move along the path.
    """
    v = spec.tool_speed
    if v is None:
        raise RedresError("timing.tool_speed: not set")
    rows = np.asarray(trajectory, dtype=float)
    if len(rows) < 3:
        raise ToolSpeedError("timing.tool_speed: the path needs at least two poses")
    seam = rows[1:]
    path = interpolate_path(seam, limits)
    if path.kind == "none":
        raise ToolSpeedError("timing.tool_speed: the arm does not move from pose 1 to the last")
    knots = path.knots
    fractions = np.arange(DENSE) / DENSE
    s_grid = np.concatenate(
        [(knots[:-1, None] + np.diff(knots)[:, None] * fractions).ravel(), knots[-1:]]
    )
    sigma_grid = tool_speed(path(s_grid), path(s_grid, 1))
    first_pose = np.searchsorted(path.row_knot, np.arange(len(knots)))  # seam row of each knot
    if np.any(sigma_grid < STILL):
        k = int(np.argmax(sigma_grid < STILL))
        pose = int(first_pose[min(k // DENSE, len(knots) - 1)]) + 1
        raise ToolSpeedError(
            f"timing.tool_speed: the tool point stands still near pose {pose} while the joints "
            "move (a turn about the tool point): no speed to hold there"
        )
    from scipy.interpolate import CubicSpline

    sigma = CubicSpline(s_grid, sigma_grid)
    clock = CubicSpline(s_grid, sigma_grid / v).antiderivative()  # t(s) on the seam [s]
    seam_time = float(clock(knots[-1]))

    def seam_at(t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        t_grid = clock(s_grid)
        s = np.interp(t, t_grid, s_grid)
        for _ in range(NEWTON_STEPS):  # dt/ds = σ / v
            s = np.clip(s - (clock(s) - t) * v / sigma(s), knots[0], knots[-1])
        sd = v / sigma(s)
        sdd = -(v**2) * sigma(s, 1) / sigma(s) ** 3
        d1 = path(s, 1)
        return path(s), d1 * sd[:, None], path(s, 2) * (sd**2)[:, None] + d1 * sdd[:, None]

    names = list(joint_names)
    _check_feasible(s_grid, path, sigma, v, spec, names)
    start_tangent, end_tangent = path(knots[:1], 1)[0], path(knots[-1:], 1)[0]
    run_up = _ramp(seam[0], start_tangent, v / float(sigma(knots[0])), spec, up=True)
    run_out = _ramp(seam[-1], end_tangent, v / float(sigma(knots[-1])), spec, up=False)
    ramp_start = run_up.at(np.zeros(1))[0][0]
    ramp_end = run_out.at(np.array([run_out.duration]))[0][0]
    for label, q in (
        ("run-up before pose 1", ramp_start),
        ("run-out after the last pose", ramp_end),
    ):
        if limits is not None:
            outside = (q < limits[:, 0]) | (q > limits[:, 1])
            if np.any(outside):
                joint = joint_names[int(np.argmax(outside))]
                raise ToolSpeedError(f"timing.tool_speed: the {label} leaves {joint}'s limits")
    segments: list[_Segment] = []
    lead_in = float(np.linalg.norm(ramp_start - rows[0])) > 1e-12
    if lead_in:
        segments.append(line_move(rows[0], ramp_start, spec))
    segments += [run_up, _Segment(seam_time, seam_at), run_out]
    starts = np.concatenate([[0.0], np.cumsum([seg.duration for seg in segments])])
    seam_start = float(starts[-3])
    pose_times = np.concatenate([[0.0], seam_start + clock(knots[path.row_knot])])
    duration = float(starts[-1])
    times = sample_times(duration, np.concatenate([pose_times, starts]), spec.sample_period)
    which = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(segments) - 1)
    n = rows.shape[1]
    q, dq, ddq = (np.empty((len(times), n)) for _ in range(3))
    for k, seg in enumerate(segments):
        mask = which == k
        if np.any(mask):
            q[mask], dq[mask], ddq[mask] = seg.at(times[mask] - starts[k])
    at_pose = np.searchsorted(times, pose_times)
    q[at_pose] = rows  # the knots exactly, without rounding

    # the limits at the samples of the seam too (the dense points were checked first)
    on_seam = (times >= seam_start) & (times <= seam_start + seam_time)
    s_samples = np.interp(times[on_seam] - seam_start, clock(s_grid), s_grid)
    details = _check_feasible(np.concatenate([s_grid, s_samples]), path, sigma, v, spec, names)
    # the speed itself, from forward kinematics of the samples (finite differences)
    seam_rows = np.flatnonzero(on_seam)
    tips = tool_position(q[seam_rows])
    measured = np.linalg.norm(np.diff(tips, axis=0), axis=1) / np.diff(times[seam_rows])
    error = float(np.max(np.abs(measured / v - 1.0))) if len(measured) else 0.0
    if error > SPEED_TOLERANCE:
        raise ToolSpeedError(
            f"timing.tool_speed: the sampled tool speed deviates by {error:.3%} from {v} m/s "
            f"(more than {SPEED_TOLERANCE:.0%}): try a shorter sample_period"
        )
    run_up_m = float(
        np.linalg.norm(tool_position(seam[:1])[0] - tool_position(ramp_start[None])[0])
    )
    run_out_m = float(
        np.linalg.norm(tool_position(ramp_end[None])[0] - tool_position(seam[-1:])[0])
    )
    details.update(
        {
            "tool_speed_error": error,
            "lead_in_s": float(segments[0].duration) if lead_in else 0.0,
            "run_up_s": run_up.duration,
            "seam_s": seam_time,
            "run_out_s": run_out.duration,
            "run_up_m": run_up_m,
            "run_out_m": run_out_m,
        }
    )
    return TimedTrajectory(
        times, q, dq, ddq, pose_times, duration, duration, 1.0, path.kind, details
    )


def _shifted(part: TimedTrajectory, start: float, skip_first: bool) -> tuple[FloatArray, ...]:
    """A part's samples moved to begin at ``start`` [s], its first sample dropped when it is
    the previous part's last (the same configuration at rest, at the same time)."""
    k = 1 if skip_first else 0
    return part.time[k:] + start, part.q[k:], part.dq[k:], part.ddq[k:]


def hold_tool_speed_on_seam(
    trajectory: FloatArray,
    spec: TimingSpec,
    limits: FloatArray | None,
    tool_speed: Callable[[FloatArray, FloatArray], FloatArray],
    tool_position: Callable[[FloatArray], FloatArray],
    joint_names: Sequence[str],
    seam: tuple[int, int] | None,
) -> TimedTrajectory:
    """:func:`hold_tool_speed` on the poses ``seam`` ``(first, last)`` (1-based) only: the
    approach poses before them and the retract poses after them are timed time-optimally, rest
    to rest (TOPP-RA, :func:`redres.timing.parametrize.time_parametrize`); ``None``: every pose
    is the seam."""
    from redres.timing.parametrize import time_parametrize

    rows = np.asarray(trajectory, dtype=float)
    if seam is None or seam == (1, len(rows) - 1):
        return hold_tool_speed(rows, spec, limits, tool_speed, tool_position, joint_names)
    first, last = seam
    approach = time_parametrize(rows[:first], spec, limits) if first > 1 else None
    core = hold_tool_speed(
        rows[first - 1 : last + 1], spec, limits, tool_speed, tool_position, joint_names
    )
    parts = [] if approach is None else [approach]
    parts.append(core)
    if last < len(rows) - 1:
        parts.append(time_parametrize(np.vstack([core.q[-1:], rows[last + 1 :]]), spec, limits))
    samples: list[tuple[FloatArray, ...]] = []  # (time, q, dq, ddq) of each part
    pose_times: list[FloatArray] = []
    start = 0.0
    for k, part in enumerate(parts):
        samples.append(_shifted(part, start, k > 0))
        own = part.pose_times[1:] if k > 0 else part.pose_times  # row 0 is the last part's
        pose_times.append(own + start)
        start += part.duration_s
    time, q, dq, ddq = (np.concatenate(column) for column in zip(*samples, strict=True))
    details = {
        **core.details,
        "approach_s": approach.duration_s if approach is not None else 0.0,
        "retract_s": parts[-1].duration_s if last < len(rows) - 1 else 0.0,
        "seam_poses": [first, last],
    }
    return TimedTrajectory(
        time, q, dq, ddq, np.concatenate(pose_times), start, start, 1.0, core.interpolation, details
    )
