"""The scenario copy of a result folder: ``scenario.toml`` plus the files it names, inside it.

A result folder is self-contained: ``redres plot`` and ``redres report`` rebuild the scenario
from it alone. The files a scenario names by path (a poses CSV, a URDF given by ``file``) are
copied into the folder: a plain relative name (``poses.csv``) keeps its name, anything that would
leave the folder or clash with its files goes to ``inputs/`` and the copy's text points there.
Nothing is written where the input paths point: ``file = "../shared.csv"`` becomes
``inputs/shared.csv`` in the copy, never a write next to the result folder.

The text is the user's own (comments and layout kept); only the string values of those
``file`` keys are replaced, and the rewritten text is parsed again and compared with the
original, key by key. Should that ever disagree (an exotic spelling the rewrite misses), the
copy is written from the parsed data instead, without the comments.
"""

from __future__ import annotations

import json
import math
import os
import re
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any, cast

from redres.scenario.model import InputFile, Scenario

INPUTS = "inputs"
"""The folder, inside a result folder, that holds the copies of the scenario's input files."""

# TOML strings (multi-line first) and comments; a '#' inside a string is part of the string.
_TOKEN = re.compile(
    r'(?P<string>"""(?:[^\\]|\\.)*?"""|\'\'\'.*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'[^\'\n]*\')'
    r"|(?P<comment>#[^\n]*)",
    re.S,
)
_PATH_KEY_BEFORE = re.compile(r"""(?:^|[\s{,.])["']?(?:file|srdf)["']?\s*=\s*$""")


def input_files(scenario: Scenario) -> list[InputFile]:
    """The files every kind's scenario may name by path: a poses CSV (the kind adds its own,
    :attr:`redres.core.kinds.RobotKind.input_files`)."""
    files = []
    if scenario.poses_file is not None:
        data = tomllib.loads(scenario.text)
        files.append(InputFile("path", str(data["path"]["file"]), Path(scenario.poses_file)))
    return files


def copy_name(
    written: str, taken: set[str], fallback: str, reserved: Iterable[str], inputs: str = INPUTS
) -> str:
    """Where the copy of an input file named ``written`` goes, relative to the result folder.

    A plain relative path that stays inside the folder (``poses.csv``, ``data/arm.urdf``) keeps
    its name, so the copy's text needs no change. Anything else (``../shared.csv``, an absolute
    path, a hidden name, a name the run's own files or the user's entries use) goes to
    ``inputs/<basename>`` (``inputs``: the folder of copies), made unique among ``taken``
    (``fallback`` for a name with no usable basename).
    """
    parts = Path(written).parts
    plain = (
        bool(parts)
        and not Path(written).is_absolute()
        and all(part not in ("", ".", "..") and not part.startswith(".") for part in parts)
        and parts[0] not in set(reserved) | {INPUTS, inputs}
        and "\\" not in written
    )
    if plain and written not in taken:
        taken.add(written)
        return written
    base = Path(written).name
    if base in ("", ".", "..") or base.startswith("."):
        base = fallback
    name, counter = f"{inputs}/{base}", 2
    while name in taken:
        name = f"{inputs}/{counter}-{base}"
        counter += 1
    taken.add(name)
    return name


def scenario_copy(
    scenario: Scenario,
    header: str = "",
    reserved: Iterable[str] = (),
    kind_inputs: Iterable[InputFile] = (),
    inputs: str = INPUTS,
) -> dict[str, bytes]:
    """The files of the scenario copy: ``{"scenario.toml": ..., "inputs/NAME": ...}``.

    Args:
        scenario: the scenario (its ``text`` and the files it read).
        header: comment lines put before the text (which method ran, when not the file's).
        reserved: top-level names the result folder's own files use (never a copy's name).
        kind_inputs: the files the scenario's robot kind reads (a URDF given by ``file``).
        inputs: the folder of copies (``inputs``, another name where the user holds that one).
    """
    files: dict[str, bytes] = {}
    edits: list[tuple[str, str, Any]] = []
    taken: set[str] = set()
    reserved = ("scenario.toml", *reserved)
    placed: dict[Path, str] = {}  # a file named twice is copied once
    for item in [*kind_inputs, *input_files(scenario)]:
        fallback = "robot.urdf" if item.table == "robot" else "poses.csv"
        source = item.source.resolve()
        if source in placed and item.table:
            target = placed[source]
        else:
            target = copy_name(item.written, taken, fallback, reserved, inputs)
            files[target] = item.source.read_bytes()
            placed[source] = target
        if item.meshes and item.relink is not None:
            links = {}
            for written, mesh in item.meshes:
                mesh = mesh.resolve()
                if mesh not in placed:
                    placed[mesh] = copy_name(f"../{mesh.name}", taken, "mesh", reserved, inputs)
                    files[placed[mesh]] = mesh.read_bytes()
                links[written] = os.path.relpath(placed[mesh], os.path.dirname(target) or ".")
            files[target] = item.relink(files[target], links)
            edits.extend((item.table, key, []) for key in item.clear)
        if target != item.written and item.table:
            edits.append((item.table, item.key, (item.written, target)))
    text = rewrite_file_keys(scenario.text, edits) if edits else scenario.text
    files["scenario.toml"] = (header + text).encode("utf-8")
    return files


def _table(data: dict[str, Any], dotted: str) -> dict[str, Any]:
    """The table at ``dotted`` (``robot``, ``obstacles.2``) of parsed TOML."""
    node: Any = data
    for part in dotted.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return cast(dict[str, Any], node)


def rewrite_file_keys(text: str, edits: Iterable[tuple[str, str, Any]]) -> str:
    """``text`` with each edit ``(table, key, change)`` made: ``change`` is ``(old, new)`` for a
    path value replaced, or ``[]`` for an array emptied (the text's comments kept wherever the
    edit can be made in place; else the text is written again from the parsed data)."""
    expected = tomllib.loads(text)
    by_old, emptied = {}, set()
    for table, key, change in edits:
        if isinstance(change, tuple):
            _table(expected, table)[key] = change[1]
            by_old[change[0]] = change[1]
        else:
            if key in _table(expected, table):
                _table(expected, table)[key] = change
                emptied.add(key)
    pieces, last = [], 0
    for match in _TOKEN.finditer(text):
        token = match.group("string")
        if token is None:
            continue
        line_start = text.rfind("\n", 0, match.start()) + 1
        if not _PATH_KEY_BEFORE.search(text[line_start : match.start()]):
            continue
        try:
            value = tomllib.loads(f"v = {token}")["v"]
        except tomllib.TOMLDecodeError:
            continue
        if value in by_old:
            pieces.append(text[last : match.start()])
            pieces.append(json.dumps(by_old[value], ensure_ascii=False))
            last = match.end()
    rewritten = "".join(pieces) + text[last:]
    for key in emptied:  # an array of folder names, on one line or several
        rewritten = re.sub(rf"(?m)^(\s*{key}\s*=\s*)\[[^\]#]*\]", r"\1[]", rewritten)
    try:
        if tomllib.loads(rewritten) == expected:
            return rewritten
    except tomllib.TOMLDecodeError:
        pass
    return toml_text(expected)


def toml_text(data: dict[str, Any], prefix: str = "") -> str:
    """TOML text of parsed scenario data (tables, arrays of tables, scalars, arrays)."""
    lines: list[str] = []
    tables: list[tuple[str, Any]] = []
    for key, value in data.items():
        is_tables = isinstance(value, list) and value and all(isinstance(v, dict) for v in value)
        if isinstance(value, dict) or is_tables:
            tables.append((key, value))
        else:
            lines.append(f"{_key(key)} = {_value(value)}")
    text = "\n".join(lines) + ("\n" if lines else "")
    for key, value in tables:
        name = f"{prefix}{_key(key)}"
        if isinstance(value, dict):
            text += f"\n[{name}]\n" + toml_text(value, name + ".")
        else:
            for item in value:
                text += f"\n[[{name}]]\n" + toml_text(item, name + ".")
    return text


def _key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key, ensure_ascii=False)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(_value(item) for item in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    return json.dumps(str(value))
