"""The paper's own statements about Figs. 3, 4 and 7, on both 1-D solvers."""

import numpy as np
import pytest

from slipmj.onedim import closed_form, integrator

SOLVERS = {"closed form": closed_form.solve, "integrator": integrator.simulate}


@pytest.mark.parametrize("solver", SOLVERS.values(), ids=SOLVERS.keys())
def test_fig3_pi_varying_kp(solver):
    """K_I = 30: only K_P = 10 stops in finite time; larger K_P, larger MNF, smaller TSD."""
    r = solver("pi", [10, 20, 30], 30)
    assert list(r.stopped) == [True, False, False]
    assert np.all(np.diff(r.mnf) > 0)
    assert np.all(np.diff(r.tsd) < 0)
    assert np.all(r.finite_slip)


@pytest.mark.parametrize("solver", SOLVERS.values(), ids=SOLVERS.keys())
def test_fig4_pi_varying_ki(solver):
    """K_P = 10: K_I in {20, 30} stop, 10 does not; larger K_I, larger MNF, smaller TSD."""
    r = solver("pi", 10, [10, 20, 30])
    assert list(r.stopped) == [False, True, True]
    assert np.all(np.diff(r.mnf) > 0)
    assert np.all(np.diff(r.tsd) < 0)


@pytest.mark.parametrize("solver", SOLVERS.values(), ids=SOLVERS.keys())
def test_fig7_mpi_stops_always_with_less_slip_and_the_same_force(solver):
    """K_P = 10, K_I in {10, 20, 30}: MPI stops every time, TSD below PI, MNF equal."""
    pi = solver("pi", 10, [10, 20, 30])
    mpi = solver("mpi", 10, [10, 20, 30])
    assert np.all(mpi.stopped)
    assert np.all(mpi.tsd < pi.tsd)
    np.testing.assert_allclose(mpi.mnf, pi.mnf, rtol=1e-6)
    # and it stops sooner than PI wherever PI stops at all
    assert np.all(mpi.stop_time[pi.stopped] < pi.stop_time[pi.stopped])
