"""The rest of a slide of one or two geometric modes against the brute-force sum of those
modes, and the increments it must refuse."""

from __future__ import annotations

import numpy as np
import pytest

from slipmj.core.slide_tail import rest_of_slide

#: Intervals left in the sums below (a 10 s run's 5 ms checks, about).
LEFT = 1900


def _increments(a, b, q, r, start=60, k=7):
    j = np.arange(start, start + k)
    return a * q**j + b * r**j


def _brute(a, b, q, r, start=60, k=7, left=LEFT, part=0.0):
    last = start + k - 1
    m = np.arange(1, left + 1)
    whole = (a * q ** (last + m) + b * r ** (last + m)).sum()
    return whole + part * (a * q ** (last + left + 1) + b * r ** (last + left + 1))


@pytest.mark.parametrize(
    "a, b, q, r",
    [
        (1e-4, 0.0, 0.9733, 0.0),  # the block's PI 100/500: one mode
        (1e-4, 5e-2, 0.952, 0.848),  # near critical damping: both alive
        (1e-4, -3e-2, 0.952, 0.848),  # the fast mode subtracting
        (1e-4, 1e-3, 0.97, 0.5),  # a fast mode all but gone: one mode to the tolerance
    ],
)
def test_one_or_two_modes_sum_as_the_brute_force_sum(a, b, q, r):
    rest = rest_of_slide(_increments(a, b, q, r)[None], LEFT, 0.25)
    assert rest.ok[0]
    assert rest.slip[0] == pytest.approx(_brute(a, b, q, r, part=0.25), rel=1e-8)
    assert rest.slow[0] == pytest.approx(q, rel=1e-9)


@pytest.mark.parametrize(
    "increments",
    [
        _increments(1e-4, 2e-5, 0.95, 0.9495),  # two modes too close to tell apart
        _increments(1e-4, 5e-2, 0.952, 0.848) * (1 + 1e-6 * np.arange(7) ** 2),  # a third
        _increments(1e-4, 0.0, 1.001, 0.0),  # growing
        np.array([1e-6, 2e-6, -1e-6, 1e-6, 1e-6, 1e-6, 1e-6]),  # not a slide one way
    ],
)
def test_increments_that_are_not_one_or_two_modes_are_refused(increments):
    rest = rest_of_slide(increments[None], LEFT)
    assert not rest.ok[0] and rest.slip[0] == 0.0
