"""Reading scenario files (TOML) and the built-in scenarios into :class:`Scenario` objects.

The file's ``[robot] kind`` picks the robot kind (:mod:`redres.core.kinds`), whose reader
validates the rest; the schema is documented in the README. Every field is validated at load
time, so a bad file fails before any solving with a one-line message naming the file, the key
and the value.
"""

from __future__ import annotations

import os
import tomllib
from importlib import resources
from pathlib import Path

from redres.core.kinds import get_kind, kind_names
from redres.core.limits import check_cap, file_size_problem
from redres.errors import ScenarioError, UnknownNameError
from redres.scenario.model import Scenario
from redres.scenario.schema import Table


def builtin_names() -> list[str]:
    """Names of the scenarios shipped with redres."""
    folder = resources.files("redres") / "scenarios"
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    """The TOML text of a built-in scenario."""
    if name not in builtin_names():
        raise UnknownNameError("scenario", name, builtin_names())
    return (resources.files("redres") / "scenarios" / f"{name}.toml").read_text(encoding="utf-8")


def load_scenario(name_or_path: str | os.PathLike[str] = "paper-circle") -> Scenario:
    """Load a scenario from a TOML file, or a built-in scenario by name."""
    text_name = os.fspath(name_or_path)
    path = Path(text_name)
    if not path.exists() and not text_name.endswith(".toml") and os.sep not in text_name:
        return parse_scenario(builtin_text(text_name), source=f"<builtin {text_name}>")
    text = read_text_file(path, text_name, "<file>")
    return parse_scenario(text, source=text_name, base_dir=path.parent)


def read_text_file(path: Path, source: str, key: str, cap_name: str = "scenario file") -> str:
    """The UTF-8 text of a regular file (a byte-order mark dropped), or a one-line error.

    A FIFO or a device would block or never end, so only regular files are read, and only
    within the cap ``cap_name`` of :data:`redres.core.limits.CAPS` [bytes].

    Raises:
        ScenarioError: naming ``source`` and ``key``: no such file, not a regular file, over
            the cap, not UTF-8 (with the byte offset), or unreadable.
    """
    try:
        if not path.exists():
            raise ScenarioError(source, key, "no such file")
        if not path.is_file():
            raise ScenarioError(source, key, "not a regular file (a FIFO or a device?)")
        too_large = file_size_problem(path, cap_name)
        if too_large is not None:  # refused on its size, before a byte is read
            raise ScenarioError(source, key, too_large)
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as error:
        raise ScenarioError(
            source, key, f"not UTF-8 text (byte {error.start}: {error.reason})"
        ) from None
    except OSError as error:
        raise ScenarioError(source, key, f"cannot be read ({error.strerror})") from None


def parse_scenario(text: str, source: str = "<string>", base_dir: Path | None = None) -> Scenario:
    """Parse and validate scenario TOML text."""
    too_large = check_cap("scenario file", len(text))
    if too_large is not None:
        raise ScenarioError(source, "<toml>", too_large.replace(" bytes", " characters"))
    try:
        data = tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(source, "<toml>", f"invalid TOML: {error}") from None
    except RecursionError:
        raise ScenarioError(source, "<toml>", "arrays or tables nested too deeply") from None
    except ValueError as error:  # int(): an integer beyond Python's 4,300-digit limit
        raise ScenarioError(source, "<toml>", f"unreadable number: {_digits(error)}") from None
    root = Table(source, "", data)
    robot = root.table("robot")
    name = robot.string("kind", tuple(kind_names()), default="planar")
    kind = get_kind(name)
    scenario = kind.parse(root, text, base_dir)
    check_method_takes_kind(root, scenario.solver.method, kind.name, kind.label)
    start = robot.raw("initial_joints", "free")
    if start in ("ik", "free"):  # the kind read a placeholder start
        from redres.scenario.start import resolve_ik_start

        return resolve_ik_start(scenario, free=start == "free")
    return scenario


def _digits(error: ValueError) -> str:
    """Python's message for an over-long integer, without its advice to the programmer."""
    text = str(error).split("; use sys.set_int_max_str_digits")[0]
    return text if len(text) <= 200 else text[:200] + "..."


def check_method_takes_kind(root: Table, method: str, kind: str, label: str) -> None:
    """Fail at load time when the file's method cannot solve its robot kind."""
    from redres.methods import registry as methods

    if not methods.get_method(method).takes(kind):
        raise root.table("solver").error(
            "method",
            f"cannot handle a {label} arm (methods for it: {', '.join(methods.methods_for(kind))})",
            method,
        )
