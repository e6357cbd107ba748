"""The tables of a run folder, written and read in one place: ``results.csv`` (one row
per variation, controller and gain pair) and ``pareto.csv`` (the rows on their group's
Pareto front, by increasing MNF).

Numbers are written with ``repr`` (they read back bit for bit) and ``nan`` for a run that
never stopped; :func:`parse_table` reads them back as floats (flags as ints, names as
text) and names the line and column of anything it cannot read.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from slipmj.core.groups import Group
from slipmj.core.results import RunResult
from slipmj.errors import DamagedFileError

#: The columns that say which group a row is of; then each table's own.
_GROUP_COLUMNS = ("case", "label", "vary_key", "vary_value", "controller")
RESULTS_COLUMNS = (
    *_GROUP_COLUMNS,
    "kp",
    "ki",
    "mnf",
    "tsd",
    "stop_time",
    "stopped",
    "finite_slip",
    "diverged",
    "pareto",
)
PARETO_COLUMNS = (*_GROUP_COLUMNS, "rank", "kp", "ki", "mnf", "tsd", "stop_time")
#: Columns of results.csv / pareto.csv that hold text, and those that hold integers.
_TEXT_COLUMNS = {"label", "vary_key", "controller"}
_INT_COLUMNS = {
    "case",
    "rank",
    "stopped",
    "finite_slip",
    "diverged",
    "pareto",
    # robust runs (slipmj.experiments.robust_tables)
    "member",
    "members",
    "stops_all",
    "worst_member_mnf",
    "worst_member_tsd",
    "robust_pareto",
    # searches (slipmj.experiments.search_run): the batch a pair was asked in
    "batch",
}
#: Columns every reader of a table relies on.
REQUIRED_COLUMNS = ("case", "label", "controller", "kp", "ki", "mnf", "tsd")


def _number(x) -> str:
    if isinstance(x, str):  # a varied choice field (plant.friction: stribeck)
        return x
    x = float(x)
    return repr(x) if np.isfinite(x) else ("nan" if np.isnan(x) else repr(x))


#: Integer columns whose values all lie in [0, this) are written through a table of
#: their texts (flags, member numbers), not one ``str`` call per cell.
_SMALL_INTS = 4096


def column_texts(values) -> list[str]:
    """Every value of a column as :func:`_number` writes it, integers and flags as
    integers, the whole column at once (per-cell calls dominated a robust run's time).
    Text is quoted as the csv module quotes it, so :func:`csv_lines` can join cells."""
    a = np.asarray(values)
    if a.dtype.kind in "biu":
        a = a.astype(np.int64)
        if a.size and a.min() >= 0 and a.max() < _SMALL_INTS:
            texts = np.array([str(k) for k in range(int(a.max()) + 1)], dtype=object)
            return texts[a].tolist()
        return list(map(str, a.tolist()))
    if a.dtype.kind == "f":  # repr of a Python float: 'nan', 'inf', '-inf' as _number
        return list(map(repr, a.tolist()))
    return [quote(_number(v)) for v in a.tolist()]


def quote(text: str) -> str:
    """One cell as ``csv.writer`` (minimal quoting, ``"\n"`` line ends) writes it in a row
    of several cells."""
    if any(c in text for c in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


def csv_lines(cells: Sequence, columns: Sequence[Sequence[str]]) -> str:
    """CSV lines, each the constant ``cells`` (any values, quoted here) then one text of
    each of ``columns`` (as :func:`column_texts` gives them): the text ``csv.writer``
    writes for those rows, joined in C rather than row by row (a robust run writes
    millions of cells)."""
    head = ",".join(quote(str(c)) for c in cells)
    if not columns or not len(columns[0]):
        return ""
    rows = zip(*columns)
    lines = map(",".join, rows) if not cells else (head + "," + r for r in map(",".join, rows))
    return "\n".join(lines) + "\n"


def _group_cells(g: Group, vary_key: str) -> list:
    value = "" if g.case.value is None else _number(g.case.value)
    return [g.case.index, g.label, vary_key, value, g.controller.name]


def results_table(groups: Sequence[Group], vary_key: str = "") -> str:
    """results.csv: one row per (variation, controller, gain pair), with a column for
    each numeric per-simulation extra; ``vary_key``: the experiment's ``vary`` key."""
    columns = [
        {k: v for k, v in g.result.per_simulation_extras().items() if v.dtype.kind in "fiub"}
        for g in groups
    ]
    extras = sorted({k for c in columns for k in c})
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow([*RESULTS_COLUMNS, *extras])
    for g, extra in zip(groups, columns):
        r, n = g.result, g.result.n
        on_front = np.zeros(n, bool)
        on_front[g.front] = True
        cols = [
            column_texts(a)
            for a in (
                r.kp,
                r.ki,
                r.mnf,
                r.tsd,
                r.stop_time,
                r.stopped,
                r.finite_slip,
                r.diverged,
                on_front,
            )
        ]
        more = [column_texts(extra[k]) if k in extra else [""] * n for k in extras]
        out.write(csv_lines(_group_cells(g, vary_key), [*cols, *more]))
    return out.getvalue()


def pareto_table(groups: Sequence[Group], vary_key: str = "") -> str:
    """pareto.csv: the Pareto-optimal rows of each group, by increasing MNF."""
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow(PARETO_COLUMNS)
    for g in groups:
        r, f = g.result, g.front
        cols = [column_texts(np.asarray(a)[f]) for a in (r.kp, r.ki, r.mnf, r.tsd, r.stop_time)]
        out.write(csv_lines(_group_cells(g, vary_key), [column_texts(np.arange(f.size)), *cols]))
    return out.getvalue()


def read_table(path) -> list[dict]:
    """Rows of a results.csv or pareto.csv file, numbers as floats (flags as ints)."""
    path = Path(path)
    return parse_table(path, decode_utf8(path, path.read_bytes()))


def parse_table(path: Path, text: str) -> list[dict]:
    """Rows of the CSV ``text`` of file ``path``; a damaged file names its line."""
    try:
        reader = csv.DictReader(io.StringIO(text))
        header = reader.fieldnames
        rows = list(reader)
    except csv.Error as err:
        raise DamagedFileError(path, f"not valid CSV ({err})") from None
    if not header:
        raise DamagedFileError(path, "empty (expected a header line)")
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise DamagedFileError(path, f"line 1: missing column(s) {', '.join(missing)}")
    out = []
    for line, row in enumerate(rows, start=2):
        if None in row or any(v is None for v in row.values()):
            raise DamagedFileError(
                path, f"line {line}: expected {len(header)} columns (the file is cut or damaged)"
            )
        parsed: dict = {}
        try:
            for k, v in row.items():
                if k in _TEXT_COLUMNS:
                    parsed[k] = v
                elif k == "vary_value":  # a number, or a name (plant.friction: stribeck)
                    parsed[k] = _number_or_name(v)
                elif k in _INT_COLUMNS:
                    parsed[k] = int(v)
                else:
                    parsed[k] = float(v) if v != "" else None
        except ValueError:
            raise DamagedFileError(
                path, f"line {line}: column {k}: expected a number, got {v!r}"
            ) from None
        out.append(parsed)
    return out


def _number_or_name(text: str):
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text


def decode_utf8(path: Path, data: bytes) -> str:
    """``data`` of file ``path`` as text; DamagedFileError (naming the byte) if not UTF-8."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise DamagedFileError(path, f"not UTF-8 text (byte {err.start})") from None


def timeseries(groups: Sequence[Group]) -> dict[str, np.ndarray]:
    """timeseries.npz of a time response: ``t``, ``velocity``, ``slip``, ``normal_force``,
    ``kp`` and ``ki`` of each group, keyed ``<name>_<case>_<controller>``."""
    arrays = {}
    for g in groups:
        tag = f"{g.case.index}_{g.controller.name}"
        stored = g.result.to_arrays()
        arrays.update({f"{k}_{tag}": stored[k] for k in ("kp", "ki", *RunResult.SERIES)})
    return arrays
