"""A non-editable install carries everything: the MJCF model travels as package data.

Builds slipmj with pip into a folder of its own (``--target``; the dependencies are this
environment's, so nothing is downloaded), puts that folder first on the path, and runs
commands from a folder outside the checkout.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    root = tmp_path_factory.mktemp("install")
    python = sys.executable
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--disable-pip-version-check",
            "--target",
            str(root / "site"),
            str(REPO),
        ],
        capture_output=True,
        text=True,
    )
    if build.returncode != 0:
        pytest.fail(f"pip install failed:\n{build.stderr[-2000:]}")
    # The target folder first on the path: the copy, not the checkout's editable install.
    env = {"PYTHONPATH": str(root / "site"), "PATH": "/usr/bin:/bin", "MUJOCO_GL": "disable"}
    work = root / "elsewhere"
    work.mkdir()
    return python, env, work, root / "site"


def _run(installed, *code_or_args):
    python, env, work, _ = installed
    return subprocess.run(
        [str(python), *code_or_args], cwd=work, env=env, capture_output=True, text=True, timeout=300
    )


def test_the_installed_copy_is_the_one_imported(installed):
    site = installed[3]
    out = _run(installed, "-c", "import slipmj; print(slipmj.__file__)")
    assert out.returncode == 0, out.stderr
    assert Path(out.stdout.strip()).is_relative_to(site), out.stdout
    assert (site / "slipmj" / "models" / "gripper" / "scene.xml").is_file()
    # every shipped scene travels: its MJCF, its description and its README
    for name in (
        "gripper/scene.yaml",
        "gripper/scene_capsule.xml",
        "jaws/scene.xml",
        "jaws/gripper.xml",
        "jaws/scene.yaml",
        "jaws/README.md",
    ):
        assert (site / "slipmj" / "models" / name).is_file(), name


def test_mujoco_runs_from_any_folder(installed):
    out = _run(
        installed,
        "-m",
        "slipmj",
        "simulate",
        "--backend",
        "mujoco",
        "--controller",
        "mpi",
        "--kp",
        "20",
        "--ki",
        "30",
        "--duration",
        "0.3",
        "--json",
    )
    assert out.returncode == 0, out.stderr
    assert '"tsd": 0.11' in out.stdout  # MPI 20/30 slips 0.119 m (FACTS.md)


def test_an_experiment_runs_from_any_folder(installed):
    experiment = REPO / "experiments" / "fig08_mpi_pareto.yaml"
    out = _run(
        installed,
        "-m",
        "slipmj",
        "run",
        str(experiment),
        "--set",
        "sweep.kp=[20, 40]",
        "--set",
        "sweep.ki=[30]",
        "--set",
        "backend=mujoco",
        "--set",
        "duration=0.3",
        "--set",
        "controller=mpi",
        "--quiet",
        "--no-figures",
    )
    assert out.returncode == 0, out.stderr
    # the overrides change the file: the run has a folder of its own, named by them
    folder = "fig08_mpi_pareto_mujoco_kp-20-40_ki-30_duration-0.3_controller-mpi"
    assert (installed[2] / "runs" / folder / "results.csv").is_file()


def test_the_version_is_written_once(installed):
    """pyproject.toml reads the version from slipmj.__version__: the installed metadata and
    the imported module agree, and pyproject.toml states no version of its own."""
    out = _run(
        installed,
        "-c",
        "import importlib.metadata as m, slipmj; print(m.version('slipmj'), slipmj.__version__)",
    )
    assert out.returncode == 0, out.stderr
    metadata, module = out.stdout.split()
    assert metadata == module
    tomllib = pytest.importorskip("tomllib", reason="tomllib is Python 3.11+")
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    assert "version" not in config["project"] and "version" in config["project"]["dynamic"]
    assert config["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "slipmj.__version__"}
