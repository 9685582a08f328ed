"""``report.html``: one self-contained page per result folder or compare folder.

The page holds the scenario (its TOML text), the summary table (and, for a compare folder, the
comparison table of ``compare.json``), and the pictures of :mod:`redres.plots`, embedded as
base64 data URIs. The CSS is inline and nothing is loaded from elsewhere, so the file reads the
same offline, mailed or archived. Every text goes through :func:`html.escape`. No timestamp is
written: the same folder gives the same page.

Pictures need the ``plots`` extra; without it the page is written with the tables only and a
note saying what to install.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
import stat
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from redres.errors import MissingExtraError, OutputError, RedresError
from redres.results.atomic import write_text_atomic
from redres.results.folder import SCENARIO, ResultFolder
from redres.results.folders import RESULT_FILES, folder_kind
from redres.viewer.embed import viewer_frame

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2em auto;
       max-width: 980px; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #f2f2f2; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
pre { background: #f7f7f7; border: 1px solid #ddd; padding: 0.8em; overflow-x: auto;
      font-size: 0.85em; }
figure { margin: 1em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #555; }
iframe.viewer { width: 100%; height: 600px; border: 1px solid #eee; }
.wide { max-width: 100%; overflow-x: auto; }
.wide table { font-size: 0.8em; } .wide th, .wide td { padding: 0.2em 0.35em; }
.wide td { overflow-wrap: break-word; } .wide td.num { white-space: nowrap; }
body.compare { max-width: 1160px; }
.ok { color: #1a7f37; font-weight: bold; } .bad { color: #b2182b; font-weight: bold; }
.note { background: #fff8e1; border: 1px solid #f0d58a; padding: 0.5em 0.8em; }
"""


CAPTIONS = {
    "arm.png": "The arm at evenly spaced poses along the path; black: the initial "
    "configuration, magenta: the pose with the smallest clearance; dashed rings: d0.",
    "joints.png": "Joint angles and per-step joint motion |\u0394q| against the pose index.",
    "clearance.png": "Smallest clearance per pose against d0; pose errors against the tolerance.",
    "motion.gif": "The arm moving along the path.",
    "compare.png": "Cumulative joint motion and smallest clearance per pose, one line per method.",
}

_SUMMARY_ROWS: tuple[tuple[str, str, str], ...] = (
    # (key, label, format): "mm" and "deg" scale or keep the value, "" prints it as is.
    ("scenario", "scenario", ""),
    ("method", "method", ""),
    ("status", "status", ""),
    ("message", "message", ""),
    ("solved_poses", "poses met in a row", ""),
    ("poses", "poses of the path", ""),
    ("total_displacement_l1", "\u03a3 |\u0394q| [rad]", "f4"),
    ("total_displacement_l2", "\u03a3 \u2016\u0394q\u2016 [rad]", "f4"),
    ("lower_bound_l1", "proven least \u03a3 |\u0394q| [rad]", "f4"),
    ("gap", "gap (total \u2212 bound) / total", "pct"),
    ("max_position_error_m", "max position error [mm]", "mm"),
    ("max_orientation_error_deg", "max orientation error [deg]", "f4"),
    ("min_clearance_m", "min clearance [mm]", "mm"),
    ("max_step_box_ratio", "max |\u0394q_j| / \u0394\u03b8_j", "f4"),
    ("function_evaluations", "function evaluations", "int"),
    ("wall_time_s", "wall time [s]", "f2"),
    ("verified", "verified independently", ""),
    ("seed", "seed", ""),
)


_COMPARE_COLUMNS: dict[str, tuple[str, str]] = {
    # The comparison's columns (compare.json, compare.csv) that are not in the summary table.
    "success": ("success", ""),
    "poses_met": ("poses met", ""),
    "poses": ("poses", ""),
    **{key: (label, fmt) for key, label, fmt in _SUMMARY_ROWS if key != "poses"},
    "uses_step_box": ("per-step box", ""),
    "reason": ("reason", ""),
    "out_dir": ("folder", ""),
}
"""Column label and format by key, so the comparison reads like the per-method tables."""


def write_report(folder: str | os.PathLike[str], out: str | os.PathLike[str] | None = None) -> Path:
    """Draw the pictures of ``folder`` that are missing or stale and write ``report.html``.

    Pictures already there and no older than the result files (``redres run --plot``,
    ``redres plot``) are embedded as they are; the others are drawn first.

    Args:
        folder: a result folder (``redres run --out``) or a compare folder.
        out: where to write the page; default ``folder/report.html``.

    Returns:
        The path of the page.
    """
    path = Path(folder)
    kind = folder_kind(path)
    target = Path(out) if out is not None else path / "report.html"
    check_report_target(target)
    page = compare_page(path) if kind == "compare" else run_page(path)
    check_report_target(target)  # drawing took a while: look again just before the rename
    write_text_atomic(target, page)
    return target


REPORT_MARK = "Written by redres"
"""Words every page redres writes holds near its end (how an earlier report is recognised)."""


def check_report_target(target: Path) -> None:
    """Refuse, in one line, a page path whose rename would replace something not a report.

    The page is renamed into place, which would replace whatever is there: a result's own
    ``trajectory.csv``, a FIFO, a device node, a symbolic link. Only a missing path or an
    earlier page of redres's (a regular file ending with its note) is replaced.

    Raises:
        OutputError: ``target`` exists and is not an earlier report.
    """
    try:
        info = os.lstat(target)
    except FileNotFoundError:
        return
    except OSError as error:
        raise OutputError(f"{target}: cannot write the report there ({error.strerror})") from None
    if stat.S_ISLNK(info.st_mode):
        what = "a symbolic link"
    elif stat.S_ISDIR(info.st_mode):
        what = "a folder"
    elif not stat.S_ISREG(info.st_mode):
        what = "not a regular file (a FIFO, a socket or a device)"
    elif not _is_report(target, info.st_size):
        what = "a file that is not a report redres wrote"
    else:
        return
    raise OutputError(f"{target}: {what}; the report replaces nothing else: name a new file")


def _is_report(path: Path, size: int) -> bool:
    """Whether ``path`` is a page redres wrote: HTML starting as :func:`_document`'s, with its
    closing note in the last few kilobytes."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(64)
            handle.seek(max(0, size - 4096))
            tail = handle.read()
    except OSError:
        return False
    return head.startswith(b"<!DOCTYPE html>") and REPORT_MARK.encode() in tail


def run_page(folder: Path) -> str:
    """The page of one result folder."""
    summary = ResultFolder(folder).read_summary()
    title = f"redres report: {summary.get('scenario', folder.name)} - {summary.get('method', '')}"
    parts = [f"<h1>{_e(title)}</h1>", _verdict(summary), "<h2>Summary</h2>"]
    parts.append(summary_table(summary))
    parts.append("<h2>3-D replay</h2>")
    parts.append(viewer_frame(folder, [folder / name for name in RESULT_FILES]))
    parts.append("<h2>Pictures</h2>")
    parts.extend(_run_pictures(folder, gif=True))
    parts.append("<h2>Scenario</h2>")
    parts.append(_scenario_text(folder))
    parts.append(_details("Options and method information", summary, ("options", "info")))
    return _document(title, parts)


def compare_page(folder: Path) -> str:
    """The page of a compare folder: comparison table, compare.png, one section per method."""
    from redres.plots.compare_plot import method_folders

    methods = method_folders(folder)
    scenario_name = ResultFolder(methods[0]).read_summary().get("scenario", folder.name)
    title = f"redres comparison: {scenario_name}"
    parts = [f"<h1>{_e(title)}</h1>", "<h2>Comparison</h2>", comparison_table(folder)]
    parts.extend(_pictures(folder, [("compare.png", _draw_compare)]))
    parts.append("<h2>3-D replay</h2>")
    parts.append(viewer_frame(folder, [m / name for m in methods for name in RESULT_FILES]))
    for method_dir in methods:
        summary = ResultFolder(method_dir).read_summary()
        parts.append(f"<h2>{_e(method_dir.name)}</h2>")
        parts.append(_verdict(summary))
        parts.append(summary_table(summary))
        parts.extend(_run_pictures(method_dir, gif=False))
    parts.append("<h2>Scenario</h2>")
    parts.append(_scenario_text(methods[0]))
    return _document(title, parts, wide=True)


def summary_table(summary: dict[str, Any]) -> str:
    """A two-column table of the figures of ``summary.json``."""
    rows = [
        (label, _format(summary[key], fmt)) for key, label, fmt in _SUMMARY_ROWS if key in summary
    ]
    failures = summary.get("verification_failures") or []
    if failures:
        rows.append(("verification failures", "; ".join(str(f) for f in failures)))
    body = "".join(f"<tr><th>{_e(label)}</th><td>{_e(value)}</td></tr>" for label, value in rows)
    return f"<table>{body}</table>"


def comparison_table(folder: Path) -> str:
    """The rows of ``compare.json`` (or ``compare.csv``) as a table, columns as found.

    Known columns are labelled and formatted like the summary table (mm, deg, rad with 4
    decimals); others keep their key and print 6 significant digits. A column empty in every
    row is left out, and so is the folder when every method's is ``DIR/<method>/``: the table
    has to fit the page.
    """
    rows = [_relative_folder(row, folder) for row in _comparison_rows(folder)]
    if not rows:
        return '<p class="note">No compare.json or compare.csv in this folder.</p>'
    columns = list(dict.fromkeys(key for row in rows for key in row))  # in order of appearance
    usual = all(row.get("out_dir") == f"{row.get('method')}/" for row in rows)
    columns = [
        c
        for c in columns
        if any(row.get(c) not in (None, "") for row in rows) and not (c == "out_dir" and usual)
    ]
    head = "".join(f"<th>{_e(_COMPARE_COLUMNS.get(c, (c, ''))[0])}</th>" for c in columns)
    body = []
    for row in rows:
        cells = []
        for column in columns:
            fmt = _COMPARE_COLUMNS.get(column, (column, "auto"))[1] or "auto"
            value = _cell_value(row.get(column, ""), fmt)
            numeric = isinstance(value, int | float) and not isinstance(value, bool)
            klass = ' class="num"' if numeric else ""
            cells.append(f"<td{klass}>{_e(_format(value, fmt))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    # Wrapped so a wide comparison scrolls inside its box instead of running off the page.
    return f'<div class="wide"><table><tr>{head}</tr>{"".join(body)}</table></div>'


def _relative_folder(row: dict[str, Any], folder: Path) -> dict[str, Any]:
    """The row with its ``out_dir`` inside ``folder`` shown relative to it (``slsqp/``): an
    absolute path is the widest cell of the table and says nothing the page does not."""
    out_dir = row.get("out_dir")
    if isinstance(out_dir, str) and out_dir:
        try:
            relative = Path(out_dir).resolve().relative_to(folder.resolve())
        except ValueError:
            return row
        return row | {"out_dir": f"{relative.as_posix()}/"}
    return row


def _cell_value(value: Any, fmt: str) -> Any:
    """A value of ``compare.csv`` (text) as the number or boolean ``compare.json`` holds."""
    if not isinstance(value, str):
        return value
    if value in ("true", "false"):
        return value == "true"
    if fmt in ("mm", "f2", "f4", "int", "auto") and value:
        for kind in (int, float):
            try:
                return kind(value)
            except ValueError:
                pass
    return value


def _comparison_rows(folder: Path) -> list[dict[str, Any]]:
    """Rows of the comparison: a list of objects, or an object holding one, or a CSV."""
    if (folder / "compare.json").is_file():
        data = _read_json(folder / "compare.json")
        return _rows_of(data)
    if (folder / "compare.csv").is_file():
        import csv

        text = (folder / "compare.csv").read_text(encoding="utf-8")
        return [dict(row) for row in csv.DictReader(text.splitlines())]
    return []


def _rows_of(data: Any) -> list[dict[str, Any]]:
    if isinstance(data, list):
        return [row if isinstance(row, dict) else {"value": row} for row in data]
    if isinstance(data, dict):
        for key in ("rows", "methods", "results"):
            if isinstance(data.get(key), list):
                return _rows_of(data[key])
        if data and all(isinstance(v, dict) for v in data.values()):
            return [{"method": k, **v} for k, v in data.items()]
        return [data]
    return []


def _run_pictures(folder: Path, gif: bool) -> list[str]:
    names = ["arm.png", "joints.png", "clearance.png"] + (["motion.gif"] if gif else [])

    def draw(target: Path) -> list[Path]:
        if pictures_up_to_date(target, names):  # drawn by `run --plot` or `plot`: reuse them
            return []
        from redres.plots import write_plots

        return write_plots(target, gif=gif)

    return _pictures(folder, [(name, draw) for name in names])


def pictures_up_to_date(folder: Path, names: Iterable[str]) -> bool:
    """Whether every picture exists and is no older than the result files it is drawn from.

    A run written again into the same folder leaves the old pictures behind; comparing
    modification times catches that without drawing anything.
    """
    inputs = [folder / name for name in RESULT_FILES]
    return all(_newer_than(folder / name, inputs) for name in names)


def _newer_than(picture: Path, inputs: Iterable[Path]) -> bool:
    """``picture`` exists and was modified no earlier than any existing file of ``inputs``."""
    if not picture.is_file():
        return False
    newest = max((p.stat().st_mtime_ns for p in inputs if p.is_file()), default=0)
    return picture.stat().st_mtime_ns >= newest


def _draw_compare(folder: Path) -> list[Path]:
    from redres.plots import method_folders, write_compare_plot

    inputs = [folder / name for name in ("compare.json", "compare.csv")]
    inputs += [m / name for m in method_folders(folder) for name in RESULT_FILES]
    if _newer_than(folder / "compare.png", inputs):
        return []
    return [write_compare_plot(folder)]


def _pictures(folder: Path, wanted: Iterable[tuple[str, Any]]) -> list[str]:
    """Draw the pictures (each drawing function once) and embed them; a note if impossible."""
    done: set[int] = set()
    parts = []
    for name, draw in wanted:
        if id(draw) not in done:
            done.add(id(draw))
            try:
                draw(folder)
            except MissingExtraError as error:
                return [f'<p class="note">No pictures: {_e(str(error))}</p>']
        parts.append(_figure(folder / name, CAPTIONS.get(name, name)))
    return parts


def _figure(path: Path, caption: str) -> str:
    mime = "image/gif" if path.suffix == ".gif" else "image/png"
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (
        f'<figure><img src="data:{mime};base64,{data}" alt="{_e(path.name)}">'
        f"<figcaption>{_e(path.name)}: {_e(caption)}</figcaption></figure>"
    )


def _scenario_text(folder: Path) -> str:
    toml = ResultFolder(folder).scenario_file
    text = toml.read_text(encoding="utf-8") if toml.is_file() else f"(no {SCENARIO})"
    return f"<pre>{_e(text)}</pre>"


def _details(label: str, summary: dict[str, Any], keys: tuple[str, ...]) -> str:
    extra = {k: summary[k] for k in keys if k in summary}
    if not extra:
        return ""
    text = json.dumps(extra, indent=2, sort_keys=True, default=str)
    return f"<details><summary>{_e(label)}</summary><pre>{_e(text)}</pre></details>"


def _verdict(summary: dict[str, Any]) -> str:
    if not summary:
        return '<p class="note">No summary.json in this folder.</p>'
    ok = bool(summary.get("verified")) and bool(summary.get("success"))
    word = "every pose met and verified" if ok else f"not a success: {summary.get('status')}"
    return f'<p class="{"ok" if ok else "bad"}">{_e(word)}</p>'


def _format(value: Any, fmt: str) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if fmt == "mm" and isinstance(value, int | float):
        return f"{value * 1e3:.4f}"
    if fmt == "pct" and isinstance(value, int | float):
        return f"{100.0 * value:.2f} %"
    if fmt in ("f2", "f4") and isinstance(value, int | float):
        return f"{value:.{fmt[1]}f}"
    if fmt == "int" and isinstance(value, int):
        return f"{value:,}"
    if fmt == "auto" and isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, dict | list):
        return json.dumps(value, default=str)
    return str(value)


def _read_json(path: Path) -> dict[str, Any]:
    if not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise RedresError(f"{path}: invalid JSON: {error}") from None
    return data if isinstance(data, dict) else {"rows": data}


def _e(text: str) -> str:
    return html.escape(text, quote=True)


def _document(title: str, parts: list[str], wide: bool = False) -> str:
    from redres import __version__

    body = "\n".join(p for p in parts if p)
    tag = '<body class="compare">' if wide else "<body>"  # a comparison table needs the room
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{_e(title)}</title>\n<style>{CSS}</style>\n</head>\n{tag}\n{body}\n"
        f'<p class="note">{REPORT_MARK} {_e(__version__)} from the files of this '
        "folder: the tables are those of summary.json (the independent verifier's figures), "
        "the pictures are drawn from trajectory.csv and scenario.toml.</p>\n"
        "</body>\n</html>\n"
    )
