"""The stored state of a search: every batch evaluated so far, written atomically.

The sampler itself is not stored: it is rebuilt on resume by asking it again with the
same seed and telling it the stored objectives (:mod:`slipmj.search.engine`), which
also verifies the file (a batch the sampler would not ask is not reused). The file
holds, as JSON (floats written exactly, NaN as ``NaN``)::

    {"format": 1, "key": "...", "sha256": "<of the batches' canonical JSON>",
     "batches": [{"kp": [...], "ki": [...], "arrays": {"mnf": {"dtype": "float64",
                  "values": [...]}, ...}}, ...]}

``key`` names the search (its settings and the problem); :func:`load` returns no
batches, and says why, for a file that is damaged, of another search, or whose
checksum does not match.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slipmj.atomic import atomic_write
from slipmj.safe_input import NotRegularFile, read_file

#: Bumped when the file's content changes meaning.
STATE_FORMAT = 1
#: Largest state file read back, bytes (a batch of 1,000 pairs is about 100 kB).
MAX_STATE_BYTES = 1 << 30


@dataclass(frozen=True)
class Batch:
    """One evaluated batch: the gains asked, ``(n,)`` each, and what the evaluation
    returned (``mnf``, ``tsd`` and any other per-pair metric, ``(n,)`` each)."""

    kp: np.ndarray
    ki: np.ndarray
    arrays: dict

    @property
    def n(self) -> int:
        return int(self.kp.shape[0])


def _encode(batches: list[Batch]) -> list:
    return [
        {
            "kp": b.kp.tolist(),
            "ki": b.ki.tolist(),
            "arrays": {
                k: {"dtype": str(v.dtype), "values": v.tolist()}
                for k, v in sorted(b.arrays.items())
            },
        }
        for b in batches
    ]


def _digest(encoded: list) -> str:
    return hashlib.sha256(json.dumps(encoded, sort_keys=True).encode()).hexdigest()


def save(path, key: str, batches: list[Batch]) -> None:
    """Writes ``batches`` to ``path`` atomically (all of it, or the previous file stays)."""
    encoded = _encode(batches)
    text = json.dumps(
        {"format": STATE_FORMAT, "key": key, "sha256": _digest(encoded), "batches": encoded}
    )
    atomic_write(path, text)


def _decode_batch(raw) -> Batch:
    kp = np.asarray(raw["kp"], dtype=float)
    ki = np.asarray(raw["ki"], dtype=float)
    arrays = {
        k: np.asarray(v["values"], dtype=np.dtype(v["dtype"])) for k, v in raw["arrays"].items()
    }
    if kp.ndim != 1 or ki.shape != kp.shape:
        raise ValueError("gains of different lengths")
    for k, v in arrays.items():
        if v.shape != kp.shape:
            raise ValueError(f"{k} holds {v.shape} values for {kp.size} gain pairs")
    for k in ("mnf", "tsd"):
        if k not in arrays or arrays[k].dtype.kind != "f":
            raise ValueError(f"no {k} numbers")
    return Batch(kp, ki, arrays)


def load(path, key: str) -> tuple[list[Batch], str | None]:
    """The batches stored at ``path`` for the search ``key``, and why none are, if so
    (None: the file is absent or fine). The file is read without following a link, as a
    regular file of at most :data:`MAX_STATE_BYTES`; JSON nested past Python's recursion
    limit is a damaged file like any other."""
    path = Path(path)
    if not os.path.lexists(path):
        return [], None
    try:
        data = read_file(path, limit=MAX_STATE_BYTES, what="a search state", follow_links=False)
        raw = json.loads(data.decode("utf-8"))
        if not isinstance(raw, dict):
            return [], "cannot be read (expected a JSON object)"
        if raw.get("format") != STATE_FORMAT:
            return [], f"format {raw.get('format')!r}, expected {STATE_FORMAT}"
        if raw.get("key") != key:
            return [], "the state of another search (its key differs)"
        if raw.get("sha256") != _digest(raw["batches"]):
            return [], "its checksum does not match its content"
        return [_decode_batch(b) for b in raw["batches"]], None
    except NotRegularFile as err:
        return [], err.reason
    except RecursionError:
        return [], "cannot be read (nested too deeply)"
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
        return [], f"cannot be read ({err})"
