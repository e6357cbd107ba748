"""Shared test set-up: headless matplotlib and MuJoCo GL, figures closed after each test."""

import os

# MuJoCo reads MUJOCO_GL once, at import: choose a headless backend before any test
# imports mujoco (rendering tests skip where none works).
if "MUJOCO_GL" not in os.environ:
    from slipmj.gripper.gl import GLUnavailable, select_gl_library

    try:
        select_gl_library()
    except GLUnavailable:
        os.environ["MUJOCO_GL"] = "disable"

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    """No figure outlives its test."""
    yield
    plt.close("all")
