"""Tables for the book and the command line: Table 1, ours beside the paper's (text, CSV,
HTML), and a small HTML table of any list of records.

References
----------
Table 1 of the paper.
"""

from __future__ import annotations

import csv
import html
import io
import os
from collections.abc import Iterable, Mapping

from ._files import atomic_write
from .studies.table1 import Table1Row

__all__ = ["table1_records", "write_table1_csv", "format_table1", "table1_html", "html_table"]


_COLUMNS = (
    ("key", "key"), ("case", "case"), ("horizon_s", "T_mpc [s]"), ("estimate", "estimate"),
    ("avg_link_error", "avg. link error"), ("paper_avg_link_error", "paper"),
    ("avg_solve_time_s", "avg. solution time [s]"), ("paper_avg_solve_time_s", "paper"),
    ("active_constraints", "active rel. angle constraints"), ("paper_active_constraints", "paper"),
    ("rms_link_error", "RMS link error"), ("max_joint_violation_rad", "max joint violation [rad]"),
    ("max_input_violation", "max input violation"), ("failures", "failed solves"),
    ("wall_time_s", "wall time [s]"),
)


def _rows(rows) -> list:
    """``rows`` as a list of :class:`Table1Row`, or a TypeError naming ``rows``."""
    if isinstance(rows, (str, bytes, dict)) or not isinstance(rows, Iterable):
        raise TypeError(f"rows must be a list of Table1Row objects (from table1()), got "
                        f"{type(rows).__name__}")
    rows = list(rows)
    for row in rows:
        if not isinstance(row, Table1Row):
            raise TypeError(f"rows must be Table1Row objects (from table1()), "
                            f"got {type(row).__name__}")
    return rows


def table1_records(rows) -> list[dict]:
    """One flat dict per row: our three numbers beside the paper's, and a few more.

    The keys are those of the CSV file (:func:`write_table1_csv`).
    """
    out = []
    for row in _rows(rows):
        c, m = row.case, row.metrics
        out.append({
            "key": c.key, "case": c.label, "horizon_s": c.horizon, "estimate": c.estimate,
            "avg_link_error": m["avg_link_error"], "paper_avg_link_error": c.paper_error,
            "avg_solve_time_s": m["avg_solve_time"], "paper_avg_solve_time_s": c.paper_solve_time,
            "active_constraints": m["active_constraints"],
            "paper_active_constraints": c.paper_active,
            "rms_link_error": m["rms_link_error"],
            "max_joint_violation_rad": m["max_joint_violation"],
            "max_input_violation": m["max_input_violation"],
            "failures": m.get("failures", 0), "wall_time_s": m.get("wall_time", float("nan")),
        })
    return out


def write_table1_csv(rows, file) -> None:
    """Write :func:`table1_records` as CSV to a path or an open text file.

    A path is written whole or not at all (a temporary file renamed onto it once complete:
    an error or Ctrl-C on the way leaves an existing file as it was)."""
    records = table1_records(rows)
    keys = [k for k, _ in _COLUMNS]
    if isinstance(file, (str, os.PathLike)):
        if not str(file).strip():
            raise ValueError("file must name a file, got an empty name")
    elif not callable(getattr(file, "write", None)):
        raise TypeError(f"file must be a file name (str or path) or an open text file, got "
                        f"{type(file).__name__}")
    if isinstance(file, io.TextIOBase) or hasattr(file, "write"):
        writer = csv.DictWriter(file, fieldnames=keys, lineterminator="\n")
        writer.writeheader()
        writer.writerows(records)
        return
    with atomic_write(file, "w", newline="", encoding="utf-8") as fh:
        write_table1_csv(rows, fh)


def format_table1(rows) -> str:
    """A plain-text table: our three columns beside the paper's, row by row.

    Examples
    --------
    >>> from snaketutor.studies.table1 import PAPER_TABLE1
    >>> row = Table1Row(PAPER_TABLE1[0], {"avg_link_error": 0.1, "avg_solve_time": 0.002,
    ...                                   "active_constraints": 7})
    >>> print(format_table1([row]))  # doctest: +NORMALIZE_WHITESPACE
    case                     avg. link error      avg. solution time [s]  active rel. angle constr.
                             ours      paper      ours      paper         ours  paper
    T_mpc = 0.2 s            0.10000   0.00703    0.0020    0.0193           7     51
    """
    records = _rows(rows)
    lines = [
        f"{'case':<25}{'avg. link error':<21}{'avg. solution time [s]':<24}"
        f"active rel. angle constr.",
        f"{'':<25}{'ours':<10}{'paper':<11}{'ours':<10}{'paper':<14}{'ours':>4}  {'paper':>5}",
    ]
    for row in records:
        c, m = row.case, row.metrics
        lines.append(
            f"{c.label:<25}{m['avg_link_error']:<10.5f}{c.paper_error:<11.5f}"
            f"{m['avg_solve_time']:<10.4f}{c.paper_solve_time:<14.4f}"
            f"{m['active_constraints']:>4d}  {c.paper_active:>5d}"
        )
    return "\n".join(lines)


def table1_html(rows) -> str:
    """An HTML table of ours beside the paper's numbers, with the error ratio ours/paper."""
    head = ("<thead><tr><th rowspan='2'>case</th><th colspan='3'>avg. link error</th>"
            "<th colspan='2'>avg. solution time [s]</th>"
            "<th colspan='2'>nr. active rel. angle constraints</th></tr>"
            "<tr><th>ours</th><th>paper</th><th>ours / paper</th><th>ours</th><th>paper</th>"
            "<th>ours</th><th>paper</th></tr></thead>")
    body = []
    for r in table1_records(rows):
        ratio = r["avg_link_error"] / r["paper_avg_link_error"]
        body.append(
            f"<tr><td>{html.escape(r['case'])}</td><td>{r['avg_link_error']:.5f}</td>"
            f"<td>{r['paper_avg_link_error']:.5f}</td><td>{ratio:.1f}</td>"
            f"<td>{r['avg_solve_time_s']:.4f}</td><td>{r['paper_avg_solve_time_s']:.4f}</td>"
            f"<td>{r['active_constraints']}</td><td>{r['paper_active_constraints']}</td></tr>"
        )
    return (f"<table class='table snaketutor-table1'>{head}<tbody>{''.join(body)}"
            f"</tbody></table>")


def html_table(records, columns=None, formats=None) -> str:
    """A small HTML table of a list of dicts (for the book; no pandas needed).

    Parameters
    ----------
    records : list of dict
    columns : list of (key, header), optional
        Default every key of the first record.
    formats : dict, optional
        key -> format spec (e.g. ``".5f"``); others are shown with ``str``.
    """
    if isinstance(records, (str, bytes, dict)) or not isinstance(records, Iterable):
        raise TypeError(f"records must be a list of dicts, got {type(records).__name__}")
    records = list(records)
    if not records:
        raise ValueError("records must hold at least one row")
    if not all(isinstance(r, Mapping) for r in records):
        raise TypeError("records must be a list of dicts (one per row)")
    columns = [(k, k) for k in records[0]] if columns is None else list(columns)
    if not all(isinstance(c, (tuple, list)) and len(c) == 2 for c in columns):
        raise TypeError("columns must be a list of (key, header) pairs")
    missing = sorted({str(k) for k, _ in columns if any(k not in r for r in records)})
    if missing:
        raise ValueError(f"columns name keys that records lack: {missing}")
    formats = formats or {}
    if not isinstance(formats, Mapping):
        raise TypeError(f"formats must be a dict key -> format spec, got "
                        f"{type(formats).__name__}")
    head = "".join(f"<th>{html.escape(h)}</th>" for _, h in columns)
    body = []
    for r in records:
        cells = []
        for k, _ in columns:
            v = r[k]
            text = format(v, formats[k]) if k in formats and v is not None else str(v)
            cells.append(f"<td>{html.escape(text)}</td>")
        body.append(f"<tr>{''.join(cells)}</tr>")
    return (f"<table class='table snaketutor-table'><thead><tr>{head}</tr></thead>"
            f"<tbody>{''.join(body)}</tbody></table>")
