"""The paper's gain grid."""

from __future__ import annotations

import numpy as np

#: K_P from 10 to 100 N s/m and K_I from 10 to 500 N/m in steps of 1 (paper Sec. III-B).
PAPER_KP = np.arange(10.0, 101.0)  # (N s/m)
PAPER_KI = np.arange(10.0, 501.0)  # (N/m)


def gain_grid(kp_values, ki_values):
    """All pairs of ``kp_values`` x ``ki_values`` as two flat arrays, K_P-major."""
    kp, ki = np.meshgrid(np.asarray(kp_values, float), np.asarray(ki_values, float), indexing="ij")
    return kp.ravel(), ki.ravel()


def paper_grid():
    """The 91 x 491 = 44,681 gain pairs of the paper, as (kp, ki) flat arrays."""
    return gain_grid(PAPER_KP, PAPER_KI)
