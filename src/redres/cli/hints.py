"""What to try next after a run that stopped at a pose: one line under the run's summary.

The message of an unmet pose says why (``out of reach by``, ``best clearance ... between
...``, ``best position error``, ``outside the per-step box``); each reason has its usual way
out. ``--keep-going`` is offered when it was not given: it shows every pose that fails, not
only the first.
"""

from __future__ import annotations

from typing import Any

HINTS = (
    ("out of reach", "move the path closer or use a longer arm (the target is beyond reach)"),
    ("best clearance", "a smaller clearance.min_distance, or another method"),
    ("position error", "a looser tolerance.position, or another method"),
    ("orientation error", "a looser tolerance.orientation_deg, or another method"),
    ("travel angle", "a looser tolerance.travel_angle_deg, or another method"),
    ("work angle", "a looser tolerance.work_angle_deg, or another method"),
    ("twist angle", "a looser tolerance.orientation_deg (the twist's bound), or another method"),
    ("per-step box", "a wider solver.step_bounds_deg, or a method without the box"),
    ("outside its limits", "wider robot.joint_limits, or another method"),
)
"""(a phrase of the failure message, what to try)."""


def next_steps(summary: dict[str, Any], scenario: str, keep_going: bool) -> list[str]:
    """The ``next`` lines for a run that did not meet every pose (none for a success or an
    interruption)."""
    status = summary["status"]
    if status not in ("infeasible", "rejected"):
        return []
    message = summary["message"]
    tries = [hint for phrase, hint in HINTS if phrase in message]
    if status == "rejected":
        tries = ["another method: the verifier refused this one's trajectory"]
    tries.append(f"'redres compare {scenario}' to see how the other methods fare")
    if not keep_going and status == "infeasible":
        tries.append("--keep-going to see every pose that fails, not only the first")
    seen = list(dict.fromkeys(tries))  # each hint once, in order
    return [f"  next             {seen[0]}"] + [f"                   {hint}" for hint in seen[1:]]
