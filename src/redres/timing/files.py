"""Timed trajectory files: ``trajectory_timed.csv`` and ``trajectory.json``.

``trajectory_timed.csv`` starts with one comment line naming the joints, then the header
``time_s,q1..qn,dq1..dqn,ddq1..ddqn`` and one row per sample (time [s], positions [rad],
velocities [rad/s], accelerations [rad/s²]; [m], [m/s], [m/s²] for prismatic joints).

``trajectory.json`` has the layout of a ROS ``trajectory_msgs/JointTrajectory`` message as
ROS 2 serialises it (``header``, ``joint_names``, ``points`` with ``positions``,
``velocities``, ``accelerations``, ``effort`` and ``time_from_start`` as ``sec``/``nanosec``).
Floats are written in their shortest round-trip form, so positions read back exactly.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from redres.errors import RedresError
from redres.results.json_text import json_text


def timed_csv(
    joint_names: list[str], time: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
) -> str:
    """The text of ``trajectory_timed.csv``."""
    n = q.shape[1]
    header = ["time_s"] + [f"{p}{j + 1}" for p in ("q", "dq", "ddq") for j in range(n)]
    lines = ["# joint_names: " + ",".join(joint_names), ",".join(header)]
    for k in range(len(time)):
        values = [time[k], *q[k], *dq[k], *ddq[k]]
        lines.append(",".join(repr(float(v)) for v in values))
    return "\n".join(lines) + "\n"


def read_timed_csv(path: str | os.PathLike[str]) -> tuple[list[str], np.ndarray]:
    """Read ``trajectory_timed.csv``: the joint names and the ``(K, 1 + 3n)`` table."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    if len(lines) < 2 or not lines[0].startswith("# joint_names: "):
        raise RedresError(f"{path}: not a timed trajectory (no '# joint_names:' line)")
    names = lines[0][len("# joint_names: ") :].split(",")
    if not lines[1].startswith("time_s,q1"):
        raise RedresError(f"{path}: header must be 'time_s,q1,...'")
    return names, np.array([[float(v) for v in line.split(",")] for line in lines[2:]])


def _duration(seconds: float) -> dict[str, int]:
    """``builtin_interfaces/Duration``: whole seconds and nanoseconds (rounded)."""
    sec = math.floor(seconds)
    nanosec = round((seconds - sec) * 1e9)
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return {"sec": int(sec), "nanosec": int(nanosec)}


def joint_trajectory_dict(
    joint_names: list[str], time: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
) -> dict[str, object]:
    """A ``trajectory_msgs/JointTrajectory`` as a dict (see the module docstring)."""
    points = [
        {
            "positions": [float(v) for v in q[k]],
            "velocities": [float(v) for v in dq[k]],
            "accelerations": [float(v) for v in ddq[k]],
            "effort": [],
            "time_from_start": _duration(float(time[k])),
        }
        for k in range(len(time))
    ]
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": list(joint_names),
        "points": points,
    }


def timed_files(
    joint_names: list[str],
    time: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
) -> dict[str, bytes]:
    """``trajectory_timed.csv`` and ``trajectory.json`` as bytes, by file name (a run writes
    them with its other files, as one set)."""
    data = joint_trajectory_dict(joint_names, time, q, dq, ddq)
    return {
        "trajectory_timed.csv": timed_csv(joint_names, time, q, dq, ddq).encode("utf-8"),
        "trajectory.json": json_text(data).encode("utf-8"),
    }


def read_joint_trajectory(
    path: str | os.PathLike[str],
) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Read ``trajectory.json``: joint names, times [s], positions, velocities, accelerations."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        names = [str(name) for name in data["joint_names"]]
        points = data["points"]
        time = np.array(
            [p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9 for p in points]
        )
        q, dq, ddq = (
            np.array([p[key] for p in points], dtype=float).reshape(len(points), len(names))
            for key in ("positions", "velocities", "accelerations")
        )
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise RedresError(f"{path}: not a JointTrajectory file ({error})") from None
    return names, time, q, dq, ddq
