"""A small schema layer over parsed TOML: typed reads with one-line errors.

Each :class:`Table` wraps one TOML table and knows its dotted key, so every error names the
file, the full key and the bad value, e.g.
``my.toml: robot.link_lengths[2]: must be > 0 (got -0.1)``. Unknown keys are rejected with the
closest valid name suggested.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from redres.core.limits import cap, check_cap, file_size_problem
from redres.errors import ScenarioError, toml_repr

_MISSING: Any = object()


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


class Table:
    """One TOML table at dotted key ``prefix`` of file ``source``."""

    def __init__(self, source: str, prefix: str, data: object) -> None:
        if not isinstance(data, dict):
            raise ScenarioError(source, prefix or "<root>", "must be a table", _shown(data))
        self.source = source
        self.prefix = prefix
        self.data: dict[str, Any] = data

    def key(self, name: str) -> str:
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str, problem: str, value: object = None) -> ScenarioError:
        return ScenarioError(self.source, self.key(name), problem, value)

    def reject_unknown(self, allowed: Iterable[str]) -> None:
        allowed = list(allowed)
        for name in self.data:
            if name not in allowed:
                close = difflib.get_close_matches(name, allowed, n=1, cutoff=0.5)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise self.error(name, f"unknown key{hint} (valid: {', '.join(allowed)})")

    def has(self, name: str) -> bool:
        return name in self.data

    def all_or_none(self, names: Sequence[str]) -> bool:
        """Whether the keys ``names`` are given, which must be all of them or none; a one-line
        error names the first missing one otherwise."""
        given = [name for name in names if name in self.data]
        if given and len(given) < len(names):
            missing = next(name for name in names if name not in self.data)
            raise self.error(missing, f"missing: give {' and '.join(names)} together, or none")
        return bool(given)

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        if name in self.data:
            return self.data[name]
        if default is _MISSING:
            raise self.error(name, "missing required key")
        return default

    def table(self, name: str, default: Any = _MISSING) -> Table:
        value = self.raw(name, {} if default is _MISSING else default)
        return Table(self.source, self.key(name), value)

    def string(
        self, name: str, choices: Sequence[str] | None = None, default: Any = _MISSING
    ) -> str:
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise self.error(name, "must be a string", _shown(value))
        too_long = check_cap("name" if name == "name" else "string", len(value))
        if too_long is not None:  # a 200 MB name would be echoed in every table
            raise self.error(name, too_long, _shown(value))
        if choices is not None and value not in choices:
            close = difflib.get_close_matches(value, list(choices), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise self.error(name, f"must be one of {', '.join(choices)}{hint}", value)
        return value

    def number(
        self,
        name: str,
        default: Any = _MISSING,
        *,
        above: float | None = None,
        at_least: float | None = None,
        at_most: float | None = None,
        below: float | None = None,
    ) -> float:
        value = self.raw(name, default)
        return check_number(
            self, name, value, above=above, at_least=at_least, at_most=at_most, below=below
        )

    def integer(
        self,
        name: str,
        default: Any = _MISSING,
        *,
        at_least: int | None = None,
        at_most: int | None = None,
    ) -> int:
        value = self.raw(name, default)
        if not isinstance(value, int) or isinstance(value, bool):
            raise self.error(name, "must be an integer", _shown(value))
        if abs(value) > 2**63 - 1:
            raise self.error(name, "must be an integer within ±(2^63 - 1)", _shown(value))
        if at_least is not None and value < at_least:
            raise self.error(name, f"must be >= {at_least}", value)
        if at_most is not None and value > at_most:
            raise self.error(name, f"must be <= {at_most}", value)
        return value

    def numbers(
        self,
        name: str,
        default: Any = _MISSING,
        *,
        length: int | None = None,
        min_length: int = 0,
        above: float | None = None,
        at_least: float | None = None,
    ) -> tuple[float, ...]:
        value = self.raw(name, default)
        if value is None:
            return ()
        if not isinstance(value, list):
            raise self.error(name, "must be an array of numbers", _shown(value))
        if length is not None and len(value) != length:
            raise self.error(name, f"must have {length} entries, has {len(value)}", _shown(value))
        if len(value) < min_length:
            raise self.error(name, f"must have at least {min_length} entries", _shown(value))
        return tuple(
            check_number(self, f"{name}[{k}]", item, above=above, at_least=at_least)
            for k, item in enumerate(value)
        )

    def rows(self, name: str, width: int, default: Any = _MISSING) -> list[list[object]]:
        """An array of arrays of ``width`` entries each (entries are checked by the caller)."""
        value = self.raw(name, default)
        if not isinstance(value, list):
            raise self.error(name, f"must be an array of [{width} values] rows", _shown(value))
        for k, row in enumerate(value):
            if not isinstance(row, list) or len(row) != width:
                raise self.error(f"{name}[{k}]", f"must be an array of {width} values", _shown(row))
        return value


def read_poses(table: Table, folder: Path, header: Sequence[str]) -> np.ndarray:
    """The poses of a ``kind = "poses"`` path: exactly one of ``poses`` (inline rows of
    ``len(header)`` numbers) or ``file`` (a CSV read by :func:`read_pose_csv`)."""
    table.reject_unknown(("kind", "poses", "file"))
    if table.has("poses") == table.has("file"):
        raise table.error("poses", "give exactly one of 'poses' (inline) or 'file' (CSV)")
    if not table.has("poses"):
        return read_pose_csv(table, folder, header)
    rows = table.rows("poses", len(header))
    if not rows:
        raise table.error("poses", "must not be empty", rows)
    if len(rows) > MAX_POSES:
        raise table.error("poses", f"more than {MAX_POSES:,} poses", len(rows))
    return np.array(
        [
            [check_number(table, f"poses[{k}][{j}]", v) for j, v in enumerate(row)]
            for k, row in enumerate(rows)
        ]
    )


def read_pose_csv(table: Table, folder: Path, header: Sequence[str]) -> np.ndarray:
    """The poses of the CSV file named by ``table``'s ``file`` key, one row per pose.

    The file (relative to ``folder`` unless absolute) must start with the header line
    ``header`` and hold one finite value per column on every non-empty line; errors name the
    key ``file``, the file and the line.
    """
    name = table.string("file")
    path = Path(name) if Path(name).is_absolute() else folder / name
    too_large = file_size_problem(path, "poses file")
    if too_large is not None:  # checked on the size: a 2 GB file is never read
        raise table.error("file", f"{name}: {too_large}")
    lines = _poses_text(table, path, name).splitlines()
    if len(lines) - 1 > MAX_POSES:
        raise table.error("file", f"{name}: more than {MAX_POSES:,} poses", len(lines) - 1)
    found = [h.strip() for h in lines[0].split(",")] if lines else []
    if found != list(header):
        raise table.error("file", f"{name}: header must be '{','.join(header)}'", ",".join(found))
    poses = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        try:
            row = [float(v) for v in line.split(",")]
        except ValueError:
            raise table.error("file", f"{name} line {number}: not numbers", line) from None
        if len(row) != len(header) or not all(math.isfinite(v) for v in row):
            raise table.error(
                "file", f"{name} line {number}: need {len(header)} finite values", line
            )
        poses.append(row)
    if not poses:
        raise table.error("file", f"{name}: no poses", name)
    return np.array(poses)


def flag(table: Table, name: str, default: bool = False) -> bool:
    """A ``true``/``false`` key (TOML booleans only: 0 and "yes" are refused)."""
    value = table.raw(name, default)
    if not isinstance(value, bool):
        raise table.error(name, "must be true or false", _shown(value))
    return value


MAX_POSES = cap("poses")
"""Most poses a path may have, however it is given (circle, line, inline or CSV)."""
NUMBER_MAX = 1e9
"""Largest magnitude of a number in a scenario file: metres, radians and degrees beyond it are
a typo (and angles that large lose every digit of their remainder modulo 2π)."""


def _poses_text(table: Table, path: Path, name: str) -> str:
    """The UTF-8 text of a poses CSV (a byte-order mark dropped), or a one-line error."""
    try:
        if not path.is_file():
            problem = "no such file" if not path.exists() else "not a regular file"
            raise table.error("file", f"cannot read poses file: {problem}", name)
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as error:
        raise table.error(
            "file", f"poses file is not UTF-8 text (byte {error.start})", name
        ) from None
    except OSError as error:
        raise table.error("file", f"cannot read poses file: {error.strerror}", name) from None


def check_number(
    table: Table,
    name: str,
    value: object,
    *,
    above: float | None = None,
    at_least: float | None = None,
    at_most: float | None = None,
    below: float | None = None,
) -> float:
    """Check that ``value`` is a finite number within the given bounds; return it as float."""
    if not _is_number(value):
        raise table.error(name, "must be a number", _shown(value))
    try:
        number = float(value)  # type: ignore[arg-type]
    except OverflowError:
        raise table.error(name, f"must be a number within ±{NUMBER_MAX:g}", _shown(value)) from None
    if not math.isfinite(number):
        raise table.error(name, "must be finite", value)
    if abs(number) > NUMBER_MAX:
        raise table.error(name, f"must be within ±{NUMBER_MAX:g}", value)
    if above is not None and not number > above:
        raise table.error(name, f"must be > {above:g}", value)
    if at_least is not None and number < at_least:
        raise table.error(name, f"must be >= {at_least:g}", value)
    if at_most is not None and number > at_most:
        raise table.error(name, f"must be <= {at_most:g}", value)
    if below is not None and not number < below:
        raise table.error(name, f"must be < {below:g}", value)
    return number


class _Cut:
    """A value already cut for a message: its ``repr`` is the cut text."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


def _shown(value: object) -> object:
    """A value short enough for a one-line message (only the part shown is converted)."""
    text = toml_repr(value, 60)
    return value if len(text) <= 60 else _Cut(text)
