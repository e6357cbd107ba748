"""The run folder: every file a run writes or reads, in one place.

A run folder (default ``runs/<name>_<backend>``) holds::

    config.yaml     the resolved experiment (re-runnable: ``slipmj run config.yaml``)
    results.csv     one row per (variation, controller, gain pair): kp, ki, mnf, tsd, ...
    pareto.csv      the rows of results.csv on their group's Pareto front, by MNF
    timeseries.npz  recorded v, slip, f_n (time_response experiments only)
    figures/*.png   the figures (slipmj.figures.experiment)
    snapshots/*.png pictures of the MuJoCo grasp (experiments with ``snapshots:``)
    run.json        what the last invocation computed and reused, and how long it took
    parts/*.npz     finished chunks, named by a hash of everything that determines them

Every file is written atomically (:mod:`slipmj.atomic`). Readers raise
:class:`~slipmj.errors.DamagedFileError` naming the file that cannot be read.
"""

from __future__ import annotations

import csv
import io
import json
import zipfile
from pathlib import Path

import numpy as np
import yaml

from slipmj.atomic import atomic_write
from slipmj.errors import DamagedFileError

CONFIG = "config.yaml"
RESULTS = "results.csv"
PARETO = "pareto.csv"
TIMESERIES = "timeseries.npz"
RUN_INFO = "run.json"

#: Columns of results.csv / pareto.csv that hold text, and those that hold integers.
_TEXT_COLUMNS = {"label", "vary_key", "controller"}
_INT_COLUMNS = {"case", "rank", "stopped", "finite_slip", "diverged", "pareto"}


class RunFolder:
    """The files of one run folder; nothing is created until something is written."""

    def __init__(self, path):
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    # -- places ----------------------------------------------------------------------

    def file(self, name: str) -> Path:
        return self.path / name

    @property
    def parts_dir(self) -> Path:
        return self.path / "parts"

    @property
    def figures_dir(self) -> Path:
        return self.path / "figures"

    @property
    def snapshots_dir(self) -> Path:
        return self.path / "snapshots"

    def part_path(self, key: str) -> Path:
        return self.parts_dir / f"{key}.npz"

    def has(self, name: str) -> bool:
        return self.file(name).is_file()

    # -- config ----------------------------------------------------------------------

    def write_config(self, text: str) -> None:
        atomic_write(self.file(CONFIG), text)

    def config_text(self) -> str:
        return _read_text(self.file(CONFIG))

    def config(self) -> dict:
        """config.yaml as a mapping (not validated: see slipmj.experiments.schema)."""
        path = self.file(CONFIG)
        try:
            data = yaml.safe_load(self.config_text())
        except yaml.YAMLError as err:
            raise DamagedFileError(path, f"not valid YAML ({str(err).splitlines()[0]})") from None
        if data is None:
            return {}
        if not isinstance(data, dict):
            raise DamagedFileError(path, "expected a mapping at the top")
        return data

    # -- chunks ----------------------------------------------------------------------

    def save_part(self, key: str, arrays: dict) -> None:
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        atomic_write(self.part_path(key), buf.getvalue())

    def load_part(self, key: str) -> dict | None:
        """The arrays of a finished chunk, or None if it is missing or cannot be read."""
        path = self.part_path(key)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                return {k: data[k] for k in data.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile):
            return None  # damaged: the caller computes it again

    # -- tables ----------------------------------------------------------------------

    def write_table(self, name: str, text: str) -> None:
        atomic_write(self.file(name), text)

    def read_table(self, name: str) -> list[dict]:
        """Rows of results.csv or pareto.csv, numbers as floats (flags as ints)."""
        return read_table(self.file(name))

    def write_timeseries(self, arrays: dict) -> None:
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        atomic_write(self.file(TIMESERIES), buf.getvalue())

    # -- run.json --------------------------------------------------------------------

    def write_run_info(self, info: dict) -> None:
        atomic_write(self.file(RUN_INFO), json.dumps(info, indent=2) + "\n")

    def run_info(self) -> dict:
        path = self.file(RUN_INFO)
        if not path.is_file():
            return {}
        try:
            data = json.loads(_read_text(path))
        except ValueError as err:
            raise DamagedFileError(path, f"not valid JSON ({err})") from None
        if not isinstance(data, dict):
            raise DamagedFileError(path, "expected a JSON object")
        return data

    # -- pictures --------------------------------------------------------------------

    def figures(self) -> list[Path]:
        return sorted(self.figures_dir.glob("*.png")) if self.figures_dir.is_dir() else []

    def snapshots(self) -> list[Path]:
        d = self.snapshots_dir
        return sorted(d.glob("*.png")) if d.is_dir() else []


def read_table(path) -> list[dict]:
    """Rows of a results.csv or pareto.csv file, numbers as floats (flags as ints)."""
    path = Path(path)
    rows = list(csv.DictReader(io.StringIO(_read_text(path))))
    out = []
    for line, row in enumerate(rows, start=2):
        if None in row or any(v is None for v in row.values()):
            raise DamagedFileError(path, f"line {line}: expected {len(row) - (None in row)} "
                                         "columns (the file is cut or damaged)")
        parsed = {}
        try:
            for k, v in row.items():
                if k in _TEXT_COLUMNS:
                    parsed[k] = v
                elif k in _INT_COLUMNS:
                    parsed[k] = int(v)
                else:
                    parsed[k] = float(v) if v != "" else None
        except ValueError:
            raise DamagedFileError(path, f"line {line}: column {k}: expected a number, "
                                         f"got {v!r}") from None
        out.append(parsed)
    return out


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise DamagedFileError(path, f"not UTF-8 text (byte {err.start})") from None
