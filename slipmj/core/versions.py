"""The software a result was computed with: slipmj, MuJoCo, NumPy and Python versions.

Run folders (run.json and manifest.json) and the realism ladder's claims table record
them: a MuJoCo finding is a finding of one MuJoCo version until another reproduces it.
The versions are the installed distributions' (slipmj's equals ``slipmj.__version__``,
tests/test_install.py checks it); a package that is not installed reads "not installed".
"""

from __future__ import annotations

import importlib.metadata
import platform

#: The distributions whose versions a result records, in order.
PACKAGES = ("slipmj", "mujoco", "numpy")


def software() -> dict[str, str]:
    """``{"slipmj": "0.2.0", "mujoco": "4.2.0", "numpy": ..., "python": ...}``."""
    out = {}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    out["python"] = platform.python_version()
    return out


def line(versions: dict[str, str]) -> str:
    """``"MuJoCo 4.2.0, slipmj 0.2.0, NumPy 2.1.0, Python 3.11.7"`` (for tables)."""
    names = {"mujoco": "MuJoCo", "slipmj": "slipmj", "numpy": "NumPy", "python": "Python"}
    order = ("mujoco", "slipmj", "numpy", "python")
    return ", ".join(f"{names[k]} {versions[k]}" for k in order if k in versions)
