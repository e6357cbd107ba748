"""The paper's statements about Figs. 3, 4 and 7 hold in MuJoCo (held by contact friction).

The same claims as tests/onedim/test_paper_claims.py, on the MuJoCo gripper, 10 s runs as
in the paper; the closed form's stop times are the reference for "stops".
"""

import numpy as np
import pytest

from slipmj.core.plant import Plant
from slipmj.gripper.simulate import simulate
from slipmj.onedim import closed_form

#: Fig. 3 (K_P 10, 20, 30 at K_I 30) and Fig. 4 (K_I 10, 20, 30 at K_P 10), one batch.
KP = [10.0, 20.0, 30.0, 10.0, 10.0]
KI = [30.0, 30.0, 30.0, 10.0, 20.0]
FIG3 = [0, 1, 2]
FIG4 = [3, 4, 0]


@pytest.fixture(scope="module")
def pi():
    return simulate("pi", KP, KI, duration=10.0)


@pytest.fixture(scope="module")
def mpi():
    return simulate("mpi", KP, KI, duration=10.0)


def test_fig3_pi_varying_kp(pi):
    """K_I = 30: only K_P = 10 stops in finite time; larger K_P, larger MNF, smaller TSD."""
    assert list(pi.stopped[FIG3]) == [True, False, False]
    assert np.all(np.diff(pi.mnf[FIG3]) > 0)
    assert np.all(np.diff(pi.tsd[FIG3]) < 0)
    assert np.all(pi.finite_slip[FIG3])


def test_fig4_pi_varying_ki(pi):
    """K_P = 10: K_I in {20, 30} stop, 10 does not; larger K_I, larger MNF, smaller TSD;
    the stops near the exact model's (2.2186 s and 0.9139 s). K_I = 20's stop is
    borderline (static friction only just holds, v and v' are both near 0 there), so its
    time is ill-conditioned: measured 0.9 ms late at a 0.1 ms step, 9.4 ms at the scene's
    1 ms, while its TSD and MNF agree to 2e-4 (test_contact_friction checks it at 0.1 ms)."""
    assert list(pi.stopped[FIG4]) == [False, True, True]
    assert np.all(np.diff(pi.mnf[FIG4]) > 0)
    assert np.all(np.diff(pi.tsd[FIG4]) < 0)
    exact = closed_form.solve("pi", np.array(KP)[FIG4], np.array(KI)[FIG4], Plant(), 10.0)
    np.testing.assert_allclose(pi.stop_time[FIG4][1:], exact.stop_time[1:], atol=1.2e-2)
    np.testing.assert_allclose(pi.tsd[FIG4][1:], exact.tsd[1:], rtol=1e-3)


def test_fig7_mpi_stops_always_with_less_slip_and_the_same_force(pi, mpi):
    """K_P = 10, K_I in {10, 20, 30}: MPI stops every time, TSD below PI, MNF equal (to
    round-off: both follow the same PI output to its peak), and sooner than PI."""
    p_stop = pi.stopped[FIG4]
    assert np.all(mpi.stopped[FIG4])
    assert np.all(mpi.tsd[FIG4] < pi.tsd[FIG4])
    np.testing.assert_allclose(mpi.mnf[FIG4], pi.mnf[FIG4], rtol=1e-9)
    assert np.all(mpi.stop_time[FIG4][p_stop] < pi.stop_time[FIG4][p_stop])
