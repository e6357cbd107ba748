"""A picture of the grasp beside the run's time series, with a cursor at its instant.

The picture comes from :mod:`slipmj.gripper.render` (which hands it here through its
``beside`` argument, so the renderer draws no plots); this module only lays it out.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slipmj.figures.canvas import new_mosaic, save_figure

#: After the stop, the series are shown for this many stop times (the rest is flat).
AFTER_STOP = 1.5  # (-)


def time_range(recording, time: float) -> float:
    """The end of the time axis (s): the run's end, or shortly after its stop."""
    end = float(recording.t[-1])
    if np.isfinite(recording.stop_time):
        end = min(end, max(AFTER_STOP * recording.stop_time, 1.1 * time))
    return max(end, 1e-3)


def build_frame_beside_series(image: np.ndarray, recording, time: float, title: str = ""):
    """The Figure: ``image`` left, slip velocity, slip and f_n against time right, each
    with a cursor at ``time`` (s) and a dot at the value there.

    ``recording`` has ``t`` (s), ``slip`` (m), ``normal_force`` (N), ``stop_time`` (s or
    NaN) and optionally ``velocity`` (m/s, or None).
    """
    series = [
        ("velocity", "slip velocity $v$ (m/s)"),
        ("slip", r"slip $\delta$ (mm)"),
        ("normal_force", "normal force $f_n$ (N)"),
    ]
    series = [(k, lab) for k, lab in series if getattr(recording, k, None) is not None]
    height, width = image.shape[:2]
    fig, ax = new_mosaic(
        [["frame", k] for k, _ in series],
        figsize=(5.0 * width / height + 5.5, 5.2),
        width_ratios=[width / height * 1.2, 1.0],
    )
    ax["frame"].imshow(image)
    ax["frame"].set_axis_off()
    t = recording.t
    i = int(np.clip(np.searchsorted(t, time - 1e-12), 0, t.size - 1))
    end = time_range(recording, time)
    for n, (key, label) in enumerate(series):
        a = ax[key]
        y = np.asarray(getattr(recording, key), dtype=float) * (1000.0 if key == "slip" else 1)
        a.plot(t, y, color="C0", lw=1.3)
        a.axvline(t[i], color="C3", lw=1.0)  # the cursor: the picture's instant
        a.plot([t[i]], [y[i]], "o", color="C3", ms=5)
        if np.isfinite(recording.stop_time):
            a.axvline(recording.stop_time, color="0.4", lw=0.8, ls=":")
        a.set_xlim(0, end)
        a.set_ylabel(label)
        a.grid(alpha=0.3)
        if n < len(series) - 1:
            a.tick_params(labelbottom=False)
        else:
            a.set_xlabel("time $t$ (s)")
    stop = (
        f", stops at {recording.stop_time:.3g} s (dotted)"
        if np.isfinite(recording.stop_time)
        else ", never stops"
    )
    ax[series[0][0]].set_title(f"t = {t[i]:.3f} s (red){stop}", loc="left", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def frame_beside_series(image: np.ndarray, recording, time: float, title: str, path) -> Path:
    """Writes :func:`build_frame_beside_series` to ``path`` (PNG, atomically)."""
    return save_figure(build_frame_beside_series(image, recording, time, title), path)
