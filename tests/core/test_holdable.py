"""The solver-free holding check (slipmj.core.holdable) against closed forms and against
an independent reference: scipy's linear programming (HiGHS) on polyhedral cones drawn
inside and around each friction cone, which bracket the least cone use."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from slipmj.core.holdable import Contacts, least_cone_use

MU, MU_T = 0.7, 0.004  # (-), (m): the patch pads' coefficients
HALF = 0.0075  # (m): the pad points at (+-7.5, +-7.5) mm
LEVER = np.hypot(HALF, HALF)  # (m): 10.6 mm from the pad's centre


def patch(grip=20.0, mu=MU, mu_t=MU_T, tilt=0.0) -> Contacts:
    """Two parallel pads 30 mm apart, four points each at the quadrants' centroids (the
    patch scene), squeezed with ``grip`` N in all; ``tilt`` turns the whole grasp about
    world x (the pad normal), rad."""
    c, s = np.cos(tilt), np.sin(tilt)
    turn = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    points, normals, pads = [], [], []
    for pad, (x, nx) in enumerate(((-0.015, 1.0), (0.015, -1.0))):
        for y in (HALF, -HALF):
            for z in (HALF, -HALF):
                points.append(turn @ [x, y, z])
                normals.append([nx, 0.0, 0.0])
                pads.append(pad)
    k = len(points)
    tangents = np.array([[turn[:, 1], turn[:, 2]]] * k)
    return Contacts(
        np.array(points),
        np.array(normals),
        tangents,
        np.full(k, mu),
        np.full(k, mu_t),
        np.array(pads),
        np.array([grip / 2, grip / 2]),
    )


def test_pure_torsion_is_the_patch_capacity():
    """Four points per pad at lever r: the twist they hold is f_n sqrt((mu r)^2 + mu_t^2)
    (Cauchy-Schwarz on each contact's cone), 0.1687 N m at 20 N: the least cone use of a
    moment T is T over it."""
    capacity = 20.0 * np.sqrt((MU * LEVER) ** 2 + MU_T**2)
    assert capacity == pytest.approx(0.16867, abs=1e-5)
    for moment in (0.05, 0.1687, 0.3):
        hold = least_cone_use(patch(), np.zeros(3), np.array([moment, 0.0, 0.0]))
        assert hold.cone_use == pytest.approx(moment / capacity, rel=1e-7)
        assert hold.holdable == (moment < capacity)


def test_pure_load_along_the_pads_is_mu_times_the_grip():
    """A weight W along the pads needs W / (mu f_n) of the cones."""
    hold = least_cone_use(patch(), np.array([0.0, 0.0, -9.81]), np.zeros(3))
    assert hold.cone_use == pytest.approx(9.81 / (MU * 20.0), rel=1e-7)
    # the forces found balance the load: friction sums to the weight, the normals to the grip
    assert hold.friction[:, 1].sum() == pytest.approx(9.81, rel=1e-9)
    np.testing.assert_allclose(np.bincount([0] * 4 + [1] * 4, hold.normal), [10.0, 10.0])


def test_a_load_the_cones_cannot_reach_is_not_holdable():
    # along the pads' normal: the pads' forces are given, nothing balances it
    hold = least_cone_use(patch(), np.array([1.0, 0.0, 0.0]), np.zeros(3))
    assert hold.cone_use == np.inf and not hold.holdable
    # a weight beyond mu f_n
    assert not least_cone_use(patch(), np.array([0.0, 0.0, -20.0]), np.zeros(3)).holdable


def test_contacts_refuse_inconsistent_shapes():
    c = patch()
    with pytest.raises(ValueError, match="mu: expected shape"):
        Contacts(c.points, c.normals, c.tangents, c.mu[:3], c.mu_torsion, c.pad, c.pad_force)
    with pytest.raises(ValueError, match="pad: expected indices"):
        Contacts(c.points, c.normals, c.tangents, c.mu, c.mu_torsion, c.pad + 1, c.pad_force)


# -- the independent reference: polyhedral cones and linear programming --

_DIRECTIONS = 160


def _sphere(count: int) -> np.ndarray:
    """Fibonacci points on the unit sphere, ``(count, 3)``."""
    i = np.arange(count) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / count)
    azimuth = np.pi * (1.0 + 5.0**0.5) * i
    return np.column_stack(
        [np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)]
    )


def _balance(c: Contacts, force, moment):
    """Rows of the balance of ``x = (n, w)`` (``w_i = (t1/mu, t2/mu, tau/mu_t)``)."""
    k = c.count
    rows = np.zeros((6, 4 * k))
    for i in range(k):
        unit = [
            (i, c.normals[i], np.zeros(3)),
            (k + 3 * i, c.mu[i] * c.tangents[i, 0], np.zeros(3)),
            (k + 3 * i + 1, c.mu[i] * c.tangents[i, 1], np.zeros(3)),
            (k + 3 * i + 2, np.zeros(3), c.mu_torsion[i] * c.normals[i]),
        ]
        for col, f, tau in unit:
            rows[:3, col] = f
            rows[3:, col] = np.cross(c.points[i], f) + tau
    return rows, -np.concatenate([force, moment])


def _lp_feasible(c: Contacts, force, moment, s: float, inner: bool, normal=None) -> bool:
    """Is there a balance with every w_i in s n_i times the polytope? ``inner``: the hull
    of the sphere points (inside the ball), else their tangent planes (around it)."""
    k, a = c.count, _sphere(_DIRECTIONS)
    rows, rhs = _balance(c, force, moment)
    nvar = 4 * k + (k * _DIRECTIONS if inner else 0)
    eq, beq = [np.hstack([rows, np.zeros((6, nvar - 4 * k))])], [rhs]
    ub, bub = [], []
    pads = np.zeros((c.pad_force.size, nvar))
    pads[c.pad, np.arange(k)] = 1.0
    if normal is None:
        eq.append(pads)
        beq.append(c.pad_force)
    else:
        fix = np.zeros((k, nvar))
        fix[np.arange(k), np.arange(k)] = 1.0
        eq.append(fix)
        beq.append(normal)
    for i in range(k):
        if inner:  # w_i = sum_j lam_ij a_j, sum_j lam_ij <= s n_i, lam >= 0
            lam = 4 * k + i * _DIRECTIONS + np.arange(_DIRECTIONS)
            tie = np.zeros((3, nvar))
            tie[np.arange(3), k + 3 * i + np.arange(3)] = 1.0
            tie[:, lam] = -a.T
            eq.append(tie)
            beq.append(np.zeros(3))
            cap = np.zeros(nvar)
            cap[lam], cap[i] = 1.0, -s
            ub.append(cap[None])
            bub.append([0.0])
        else:  # a_j . w_i <= s n_i
            face = np.zeros((_DIRECTIONS, nvar))
            face[:, k + 3 * i : k + 3 * i + 3] = a
            face[:, i] = -s
            ub.append(face)
            bub.append(np.zeros(_DIRECTIONS))
    bounds = [(0, None)] * k + [(None, None)] * (3 * k) + [(0, None)] * (nvar - 4 * k)
    result = linprog(
        np.zeros(nvar),
        A_ub=np.vstack(ub),
        b_ub=np.concatenate(bub),
        A_eq=np.vstack(eq),
        b_eq=np.concatenate(beq),
        bounds=bounds,
        method="highs",
    )
    return result.status == 0


def _lp_cone_use(c, force, moment, inner: bool, low, high, normal=None, tol=1e-6) -> float:
    """Bisection on s between a proven infeasible ``low`` and a feasible ``high``."""
    assert not _lp_feasible(c, force, moment, low, inner, normal)
    assert _lp_feasible(c, force, moment, high, inner, normal)
    while high - low > tol:
        mid = 0.5 * (low + high)
        if _lp_feasible(c, force, moment, mid, inner, normal):
            high = mid
        else:
            low = mid
    return high


CASES = {
    # the patch grasp: a weight and the twist of a 1 cm offset, upright and turned 0.3 rad
    "weight and twist": (patch(), [0.0, 0.0, -9.81], [-0.0981, 0.0, 0.0], None),
    "turned grasp": (patch(tilt=0.3), [0.0, 0.0, -9.81], [-0.25, 0.0, 0.0], None),
    # every normal given (a simulator's spread), a moment about the long axis too
    "given normals": (
        patch(grip=30.0),
        [0.0, 2.0, -9.81],
        [-0.1, 0.0, 0.02],
        np.array([4.0, 3.0, 4.5, 3.5, 3.0, 4.0, 3.5, 4.5]),
    ),
}


@pytest.mark.parametrize("name", CASES)
def test_least_cone_use_lies_between_the_inner_and_outer_polyhedral_answers(name):
    """The polytopes bracket the true cone: s*(around) <= s* <= s*(inside), and with 160
    directions they lie within 2 % of each other (measured 1.3-1.8 %)."""
    contacts, force, moment, normal = CASES[name]
    force, moment = np.array(force), np.array(moment)
    got = least_cone_use(contacts, force, moment, normal=normal)
    # bracketed within 5 % of the answer (checked by the LPs themselves)
    low, high = 0.95 * got.cone_use, 1.05 * got.cone_use
    around = _lp_cone_use(contacts, force, moment, False, low, high, normal)
    inside = _lp_cone_use(contacts, force, moment, True, low, high, normal)
    assert inside / around < 1.02
    assert around - 1e-6 <= got.cone_use <= inside + 1e-6
    # and its forces are a balance inside the cones shrunk by cone_use
    k = contacts.count
    w = np.column_stack([got.friction / contacts.mu[:, None], got.torsion / contacts.mu_torsion])
    x = np.concatenate([got.normal, w.reshape(-1)])
    rows, rhs = _balance(contacts, force, moment)
    np.testing.assert_allclose(rows @ x, rhs, atol=1e-9)
    assert np.all(np.linalg.norm(w, axis=1) <= got.cone_use * got.normal + 1e-9)
    if normal is not None:
        np.testing.assert_allclose(got.normal, normal, atol=1e-9)
    assert k == 8
