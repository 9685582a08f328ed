"""Exceptions raised by redres.

Every error the library raises on purpose derives from :class:`RedresError`, so a caller can
catch one type. A solver that cannot meet the constraints does not raise: it returns a
:class:`~redres.core.result.Result` with ``success=False`` and the pose where it stopped.
"""

from __future__ import annotations

import difflib
import itertools
from collections.abc import Iterable


class RedresError(Exception):
    """Root of every exception redres raises on purpose."""


class ScenarioError(RedresError):
    """A scenario file or value is invalid.

    The message has the form ``FILE: KEY: PROBLEM (got VALUE)`` so that it fits on one line
    and names the file, the key and the bad value.
    """

    def __init__(self, source: str, key: str, problem: str, value: object = None) -> None:
        self.source = source
        self.key = key
        self.problem = problem
        self.value = value
        shown = toml_repr(value, SHOWN_CHARS)  # a 400-digit number, a huge array: a start
        got = "" if value is None else f" (got {shown})"
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: {problem}{got}")


class UnreachablePoseError(RedresError):
    """Some pose of the path is met by no configuration within the tolerance and the joint
    limits (obstacles ignored), found before the solve; ``poses`` lists them (1-based)."""

    def __init__(self, message: str, poses: tuple[int, ...]) -> None:
        self.poses = poses
        super().__init__(message)


class UnknownNameError(RedresError, KeyError):
    """An unknown method, option or built-in name; the message lists the valid names."""

    def __init__(self, kind: str, name: str, valid: Iterable[str]) -> None:
        valid_list = sorted(valid)
        self.kind = kind
        self.name = name
        self.valid = valid_list
        super().__init__(unknown_name_message(kind, name, valid_list))

    def __str__(self) -> str:  # KeyError would quote the message otherwise
        return str(self.args[0])


class MissingExtraError(RedresError, ImportError):
    """An optional dependency is not installed; the message names the extra to install."""

    def __init__(self, package: str, extra: str, purpose: str) -> None:
        super().__init__(
            f"{purpose} needs the optional package {package!r}: pip install 'redres[{extra}]'"
        )


class UnsupportedRobotError(RedresError):
    """A method cannot handle the problem's robot (e.g. a closed form made for planar arms)."""


SHOWN_CHARS = 100
"""Characters of a bad value a message shows (then ``... (N characters)`` or ``... (N
entries)``): enough to recognise it, and a message never grows with the input."""


def toml_repr(value: object, limit: int | None = None) -> str:
    """``value`` as a message shows it: booleans as TOML spells them (``true``, ``false``).

    Scenario values come from TOML files, so echoing Python's ``True`` would show the user a
    word their file cannot contain. Arrays and tables are spelled out element by element;
    other values keep their ``repr`` (numbers read the same, and strings stay quoted; control
    characters, terminal escapes among them, are shown escaped).

    With ``limit``, the text is cut near ``limit`` characters, and only the part shown is ever
    converted: a 200 MB string or a million-entry array costs its first ``limit`` characters,
    not a copy of itself.
    """
    if limit is None:
        return _toml_repr(value)
    if isinstance(value, str) and len(value) > limit:
        return repr(value[:limit]) + f"... ({len(value):,} characters)"
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 4 * limit:
        return f"<an integer of about {int(value.bit_length() * 0.30103):,} digits>"
    if (
        hasattr(value, "tolist")
        and not isinstance(value, str)
        and getattr(value, "size", 0) > limit
    ):
        value = value.ravel()[:limit].tolist() + ["..."]  # type: ignore[attr-defined]
    if isinstance(value, list | tuple | dict):
        entries = value.items() if isinstance(value, dict) else value
        items = list(itertools.islice(entries, limit + 1))  # never a copy of the whole
        parts: list[str] = []
        used = 0
        for item in items:
            text = (
                f"{item[0]} = {toml_repr(item[1], limit)}"
                if isinstance(value, dict)
                else toml_repr(item, limit)
            )
            parts.append(text)
            used += len(text) + 2
            if used > limit:
                break
        shown = ", ".join(parts)
        if len(parts) < len(value):
            shown += f", ... ({len(value):,} entries)"
        text = ("{" + shown + "}") if isinstance(value, dict) else ("[" + shown + "]")
        # Each level keeps its entries near ``limit``; deep nesting ([[[...[1]...]]]) adds
        # two brackets a level, so the whole is cut too.
        return text if len(text) <= limit + 40 else text[: limit + 20] + "...]"
    text = _toml_repr(value)
    return text if len(text) <= limit + 20 else text[:limit] + f"... ({len(text):,} characters)"


def _toml_repr(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_repr(item) for item in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{key} = {_toml_repr(item)}" for key, item in value.items()) + "}"
    if hasattr(value, "tolist") and not isinstance(value, str):  # numpy arrays and scalars
        return _toml_repr(value.tolist())
    return repr(value)


def closest_name(name: str, valid: Iterable[str]) -> str | None:
    """The valid name a user most likely meant by ``name``, or ``None``.

    In turn: the same name in another case; the one valid name that starts with ``name`` or
    contains it (``paper`` -> ``paper-circle``), or the closest of several such; the closest
    by :func:`difflib.get_close_matches` (a typo: ``pattern_serch`` -> ``pattern_search``).
    """
    names = list(valid)
    folded = name.casefold()
    for candidate in names:
        if candidate.casefold() == folded:
            return candidate
    if len(folded) >= 3:  # "a" is in every name: a prefix that short suggests nothing
        for test in (str.startswith, str.__contains__):
            partial = [c for c in names if test(c.casefold(), folded)]
            if partial:
                ranked = difflib.get_close_matches(name, partial, n=1, cutoff=0.0)
                return ranked[0] if ranked else partial[0]
    close = difflib.get_close_matches(name, names, n=1)
    return close[0] if close else None


def did_you_mean(name: str, valid: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for :func:`closest_name`, or ``""`` when nothing is close."""
    close = closest_name(name, valid)
    return f"; did you mean {close!r}?" if close is not None else ""


def unknown_name_message(kind: str, name: str, valid: list[str]) -> str:
    """Message for an unknown name, with the closest valid one suggested."""
    return f"unknown {kind} {name!r}{did_you_mean(name, valid)} (valid: {', '.join(valid)})"


class OptionError(RedresError, ValueError):
    """A method option has a value of the wrong type or outside its choices."""

    def __init__(self, name: str, value: object, expected: str) -> None:
        self.name = name
        self.value = value
        shown = toml_repr(value, 60)
        super().__init__(f"option {name!r} must be {expected} (got {shown})")


class OutputError(RedresError):
    """The result folder cannot be created or written."""


class FolderBusyError(OutputError):
    """Another run holds the result folder's lock (the message names its pid and host)."""


class OutputWriteError(OutputError):
    """Writing a run's files failed mid-way (full disk, read-only file system).

    The folder keeps its previous complete set of files; the CLI exits with code 3.
    """
