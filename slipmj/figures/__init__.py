"""Figures, drawn from finished results (nothing here simulates): time responses and
sweeps of RunResults (:mod:`.runs`), and the figures of an experiment run
(:mod:`.experiment`). matplotlib without pyplot (:mod:`.canvas`)."""

from slipmj.figures.mplconfig import ensure_config_dir

ensure_config_dir()  # before any module of this package imports matplotlib
