"""``trajectory.csv`` (joints per pose) and ``steps.csv`` (what happened at each pose).

``trajectory.csv`` has the header ``step,q1,...,qn``; row ``step=0`` holds the initial joints and
row i the joints at pose i [rad]. Floats are written with ``repr``, the shortest text that reads
back to the same double, so the file is byte-identical for identical results.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from redres.core.result import StepRecord
from redres.errors import RedresError


def trajectory_csv(trajectory: np.ndarray) -> str:
    """CSV text of a trajectory ``(k + 1, n)``."""
    n = trajectory.shape[1]
    lines = ["step," + ",".join(f"q{j + 1}" for j in range(n))]
    for i, row in enumerate(trajectory):
        lines.append(f"{i}," + ",".join(repr(float(v)) for v in row))
    return "\n".join(lines) + "\n"


def read_trajectory(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a ``trajectory.csv`` back into a ``(k + 1, n)`` array [rad].

    Raises:
        RedresError: one line naming the file (and the line): over the size cap, not UTF-8,
            no header, a row with another number of joints than the header (a truncated
            file), or a value that is no finite number.
    """
    from redres.core.limits import file_size_problem
    from redres.errors import toml_repr

    too_large = file_size_problem(path, "trajectory file")
    if too_large is not None:  # refused on its size, before it is read
        raise RedresError(f"{path}: {too_large}")
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError as error:
        raise RedresError(f"{path}: not UTF-8 text (byte {error.start}: {error.reason})") from None
    if not lines or not lines[0].startswith("step,q1"):
        raise RedresError(f"{path}: not a trajectory file (header must be 'step,q1,...')")
    joints = len(lines[0].split(",")) - 1
    rows: list[list[float]] = []
    for number, line in enumerate(lines[1:], start=2):
        fields = line.split(",")
        shown = toml_repr(line, 80)
        try:
            step, values = int(fields[0]), [float(v) for v in fields[1:]]
        except ValueError:
            raise RedresError(f"{path} line {number}: not numbers: {shown}") from None
        if step != len(rows):
            raise RedresError(f"{path} line {number}: step {step}, expected {len(rows)}")
        if len(values) != joints:  # a file cut short in the middle of a row
            raise RedresError(
                f"{path} line {number}: {len(values)} joint values, the header names {joints} "
                f"(a truncated file?): {shown}"
            )
        if not all(math.isfinite(v) for v in values):
            raise RedresError(f"{path} line {number}: values must be finite: {shown}")
        rows.append(values)
    return np.array(rows, dtype=float).reshape(len(rows), joints)


def steps_csv(steps: tuple[StepRecord, ...]) -> str:
    """CSV text of the per-pose records."""
    header = (
        "pose,met,position_error_m,orientation_error_deg,min_clearance_m,clearance_pair,"
        "step_l1_rad,evaluations,iterations,wall_time_s,message"
    )
    lines = [header]
    for r in steps:
        clearance = "inf" if math.isinf(r.min_clearance_m) else repr(r.min_clearance_m)
        message = r.message.replace('"', "'")
        lines.append(
            f"{r.pose},{int(r.met)},{r.position_error_m!r},"
            f"{math.degrees(r.orientation_error_rad)!r},{clearance},"
            f'"{r.clearance_pair}",{r.step_l1!r},'
            f'{r.evaluations},{r.iterations},{r.wall_time_s:.6f},"{message}"'
        )
    return "\n".join(lines) + "\n"
