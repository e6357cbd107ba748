"""RunResult's algebra: take, concat, to_arrays / from_arrays.

The reference is the closed form, which solves every gain pair on its own: solving a
subset or a union of gain pairs gives, bit for bit, the rows that take and concat
make. The arrays go through np.savez / np.load(allow_pickle=False), as a chunk file does.
"""

from __future__ import annotations

import dataclasses
import io

import numpy as np
import pytest

from slipmj.core.controllers import MPI, PI, Controller
from slipmj.core.plant import Plant
from slipmj.core.results import RunResult
from slipmj.onedim import closed_form

KP = np.array([10.0, 20.0, 55.0, 100.0, 30.0])
KI = np.array([30.0, 30.0, 140.0, 500.0, 10.0])
T = np.linspace(0.0, 2.0, 11)


def _solve(controller, kp=KP, ki=KI, **kw) -> RunResult:
    return closed_form.solve(controller, kp, ki, Plant(), 2.0, t_eval=T, **kw)


def _assert_same(a: RunResult, b: RunResult):
    assert (a.controller, a.method, a.duration) == (b.controller, b.method, b.duration)
    for k in RunResult.METRICS + RunResult.SERIES:
        x, y = getattr(a, k), getattr(b, k)
        assert (x is None) == (y is None), k
        if x is not None:
            assert x.dtype == y.dtype, k
            np.testing.assert_array_equal(x, y, err_msg=k)
    assert a.extras.keys() == b.extras.keys()
    for k in a.extras:
        np.testing.assert_array_equal(a.extras[k], b.extras[k], err_msg=k)
        assert type(a.extras[k]) is type(b.extras[k]), k


def _with_extras(r: RunResult) -> RunResult:
    n = r.n
    return dataclasses.replace(
        r,
        extras={
            "ended_at": np.linspace(0, 1, n),
            "dropped": np.arange(n) % 2 == 0,
            "contact_normal_force": np.ones((n, T.size)),
            "timestep": 1e-3,
            "contact": "noslip",
            "nthread": 2,
        },
    )


def test_take_is_solving_those_pairs_alone():
    full = _solve(MPI)
    for idx in ([3, 0, 2], np.array([True, False, False, True, True]), slice(1, 4)):
        want = _solve(MPI, KP[idx], KI[idx])
        _assert_same(full.take(idx), want)


def test_take_picks_the_per_simulation_extras_only():
    r = _with_extras(_solve(PI)).take([4, 1])
    np.testing.assert_array_equal(r.extras["ended_at"], [1.0, 0.25])
    np.testing.assert_array_equal(r.extras["dropped"], [True, False])
    assert r.extras["contact_normal_force"].shape == (2, T.size)
    assert (r.extras["timestep"], r.extras["contact"]) == (1e-3, "noslip")


def test_concat_is_solving_the_union():
    a, b = _solve(MPI, KP[:2], KI[:2]), _solve(MPI, KP[2:], KI[2:])
    _assert_same(RunResult.concat([a, b]), _solve(MPI))
    r = _with_extras(_solve(PI))
    _assert_same(RunResult.concat([r.take(slice(0, 3)), r.take(slice(3, None))]), r)


def test_concat_joins_methods_and_refuses_a_mix():
    a = _solve(MPI, KP[:2], KI[:2])
    b = dataclasses.replace(_solve(MPI, KP[2:], KI[2:]), method="piecewise-exact")
    assert RunResult.concat([a, b]).method == "closed-form+piecewise-exact"
    with pytest.raises(ValueError, match="one controller"):
        RunResult.concat([a, _solve(PI)])
    with pytest.raises(ValueError, match="recorded times"):
        RunResult.concat([a, closed_form.solve(MPI, KP, KI, Plant(), 2.0)])


@pytest.mark.parametrize(
    "controller", [MPI, Controller("ctl.py:C", {"w": [1, 2.5], "opt": {"on": True}})]
)
def test_arrays_round_trip_through_a_file(controller):
    r = dataclasses.replace(_with_extras(_solve(MPI)), controller=controller)
    buf = io.BytesIO()
    np.savez(buf, **r.to_arrays())
    buf.seek(0)
    with np.load(buf, allow_pickle=False) as data:
        back = RunResult.from_arrays({k: data[k] for k in data.files})
    _assert_same(back, r)
    assert back.controller.params.thaw() == controller.params.thaw()


def test_arrays_without_series_stay_without():
    r = closed_form.solve(PI, KP, KI, Plant(), 2.0)
    arrays = r.to_arrays()
    assert not set(RunResult.SERIES) & set(arrays)
    _assert_same(RunResult.from_arrays(arrays), r)
    del arrays["mnf"]
    with pytest.raises(KeyError, match="mnf"):
        RunResult.from_arrays(arrays)
