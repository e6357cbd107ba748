"""Can a grasp hold a load? A solver-free check: contact forces inside every friction cone,
torsion included, that balance the load, and the least share of the cones they need.

A rigid object touches force-controlled pads at ``k`` contact points. Contact ``i`` (at
``p_i``, unit normal ``N_i`` into the object, tangents ``T1_i``, ``T2_i``) can push with a
normal force ``n_i >= 0``, rub with a tangential force ``(t1_i, t2_i)`` and twist with a
moment ``tau_i`` about its normal, inside MuJoCo's elliptic cone of condim 4 (the contact
model the scenes use)::

    sqrt((t1_i / mu_i)^2 + (t2_i / mu_i)^2 + (tau_i / mu_t,i)^2) <= n_i

(``mu`` the sliding coefficient, ``mu_t`` the torsional one, m). The pads are
force-controlled: pad ``g``'s normal forces sum to its applied force ``F_g``, while how
that force spreads over the pad's points is free (a rigid object on a rigid, flat pad is
statically indeterminate). The contact forces must balance the external load on the
object (gravity at its centre of mass, any disturbance): a force ``F`` and a moment ``M``
about a stated point.

The **least cone use** ``s*`` is the smallest ``s`` for which some such set of contact
forces stays inside every cone shrunk by ``s`` (``||(t1/mu, t2/mu, tau/mu_t)|| <= s n``):
the load is holdable exactly when ``s* <= 1``, and ``1 - s*`` is the grasp's margin (the
friction coefficients could fall by that fraction and the load would still be held).
``s*`` does not depend on any simulator: it is what a converged contact solver must
reproduce (a held object needs ``s* <= 1``; an object that a solver lets slip although
``s* < 1`` is the solver's, not the grasp's).

Method: for a fixed ``s`` the constraints are convex (second-order cones and an affine
set). :func:`least_cone_use` first finds a point strictly inside the cones shrunk by
some ``s`` (doubling ``s``), then runs Dinkelbach's iteration for the largest ratio
``||w_i|| / n_i`` (Crouzeix, Ferland and Schaible, 1985): at ``s`` = the point's own use,
it maximises the common slack ``z`` of ``||w_i|| <= s n_i - z c_i`` (``c`` the point's
normal forces), which moves to a point of smaller use, until no slack is left. Each
maximisation is a log-barrier Newton method on the affine set's null space (Boyd and
Vandenberghe, *Convex Optimization*, sections 4.2.5 and 11.3). NumPy only; 0.05-0.3 s
for the 8 contacts of the patch scene.

Units: N, m, N m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Absolute precision of ``s*`` (-).
CONE_USE_TOL = 1e-8
#: The balance equations count as solvable within this residual, relative to the load
#: and the pad forces (-).
BALANCE_TOL = 1e-9
#: Above this cone use the load counts as not holdable at any friction (-): the search
#: doubles ``s`` up to it.
CONE_USE_MAX = 1e6
#: Barrier method: the weight's growth per outer step, Newton steps per centring.
_T_GROWTH, _NEWTON_STEPS = 50.0, 50
#: The barrier's final gap (unit forces), and the most tests of s.
_GAP_TOL, _ROOT_STEPS = 1e-9, 200
#: A centring is done when the Newton decrement falls below this.
_DECREMENT_TOL = 1e-7


@dataclass(frozen=True)
class Contacts:
    """The grasp's contact points, each ``(k, ...)``.

    Attributes:
      points: positions, m, ``(k, 3)``.
      normals: unit normals pointing into the object, ``(k, 3)``.
      tangents: two unit tangents per contact, orthogonal to its normal and to each
        other, ``(k, 2, 3)``.
      mu: sliding friction coefficients (-), ``(k,)``.
      mu_torsion: torsional coefficients, m, ``(k,)`` (> 0).
      pad: which pad each contact belongs to, integers ``0..npad-1``, ``(k,)``.
      pad_force: each pad's total normal force, N, ``(npad,)``.
    """

    points: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    mu: np.ndarray
    mu_torsion: np.ndarray
    pad: np.ndarray
    pad_force: np.ndarray

    def __post_init__(self):
        k = np.asarray(self.points).shape[0]
        shapes = {
            "points": (k, 3),
            "normals": (k, 3),
            "tangents": (k, 2, 3),
            "mu": (k,),
            "mu_torsion": (k,),
            "pad": (k,),
        }
        for name, shape in shapes.items():
            value = np.asarray(getattr(self, name), int if name == "pad" else float)
            if value.shape != shape:
                raise ValueError(f"{name}: expected shape {shape}, got {value.shape}")
            object.__setattr__(self, name, value)
        force = np.asarray(self.pad_force, float).reshape(-1)
        object.__setattr__(self, "pad_force", force)
        if k == 0 or self.pad.min() < 0 or self.pad.max() >= force.size:
            raise ValueError("pad: expected indices into pad_force, one per contact")
        if np.any(self.mu <= 0) or np.any(self.mu_torsion <= 0):
            raise ValueError("mu, mu_torsion: expected positive coefficients")

    @property
    def count(self) -> int:
        return int(self.points.shape[0])


@dataclass(frozen=True)
class Hold:
    """The answer of :func:`least_cone_use`.

    Attributes:
      cone_use: ``s*`` (-); ``inf`` where no contact forces balance the load at all (a
        load the cones cannot reach, e.g. along a normal against a pad force).
      holdable: ``cone_use <= 1``.
      normal: the normal forces of the set found at ``s*``, N, ``(k,)``.
      friction: its tangential forces ``(t1, t2)``, N, ``(k, 2)``.
      torsion: its torsional moments, N m, ``(k,)``.
    """

    cone_use: float
    normal: np.ndarray
    friction: np.ndarray
    torsion: np.ndarray

    @property
    def holdable(self) -> bool:
        return bool(self.cone_use <= 1.0)

    @property
    def margin(self) -> float:
        """``1 - cone_use``: the fraction by which friction could fall, still holding."""
        return 1.0 - self.cone_use


def least_cone_use(
    contacts: Contacts,
    force: np.ndarray,
    moment: np.ndarray,
    about: np.ndarray | None = None,
    normal: np.ndarray | None = None,
    tol: float = CONE_USE_TOL,
) -> Hold:
    """The least cone use ``s*`` of the contact forces that balance a load (module doc).

    Args:
      contacts: the contact points, their cones and the pads' forces.
      force: the external force on the object (everything but the contacts), N, ``(3,)``.
      moment: the external moment on the object about ``about``, N m, ``(3,)``.
      about: the point the moment is taken about, m, ``(3,)``; default the origin.
      normal: None: each pad's force may spread over its points in any way (the rigid
        grasp's best case). Or the normal force of every contact, N, ``(k,)`` (e.g. what a
        simulator's contacts carry): then only the friction is sought (the pads' sums are
        then these forces' sums).
      tol: absolute precision of ``s*``.
    """
    problem = _Problem(contacts, force, moment, about, normal)
    if not problem.balanced:
        return _unholdable(contacts.count)
    # 1. a point strictly inside some shrunk cones with every n_i > 0: the largest common
    #    slack z of ||w_i|| <= s n_i - z and n_i >= z, at doubling s
    s, y = 1.0, problem.start
    while True:
        z, _, y = problem.max_slack(s, y, np.ones(contacts.count), normal_slack=True)
        if z > 0:
            break
        s *= 2.0
        if s > CONE_USE_MAX:
            return _unholdable(contacts.count)
    # 2. Dinkelbach's iteration for the largest ratio (Crouzeix, Ferland and Schaible,
    #    1985): at s = the point's use, the largest slack of ||w_i|| <= s n_i - z c_i
    #    (c = the point's normal forces) moves to a point of smaller use, until none has
    #    room (z within the barrier's gap of 0): s is then s*.
    best = problem.use(y)
    for _ in range(_ROOT_STEPS):
        n, _ = problem._parts(y)
        z, _, y_new = problem.max_slack(best, y, n, normal_slack=False)
        use = problem.use(y_new)
        if not use < best:
            break
        y, done = y_new, best - use <= tol
        best = use
        if done or z <= _GAP_TOL:
            break
    return problem.hold(y)


def _max_step(u, w, a, du, dw, da) -> float:
    """The largest h with ``u + h du > |w + h dw|`` and ``a + h da > 0`` (inf if none
    binds): the roots of the quadratic ``(u + h du)^2 - |w + h dw|^2`` and of the linear
    ``a + h da``, per contact."""
    with np.errstate(divide="ignore", invalid="ignore"):
        qa = du * du - (dw * dw).sum(axis=1)
        qb = 2.0 * (u * du - (w * dw).sum(axis=1))
        qc = u * u - (w * w).sum(axis=1)
        root = np.sqrt(np.maximum(qb * qb - 4.0 * qa * qc, 0.0))
        real = qb * qb - 4.0 * qa * qc >= 0
        roots = np.concatenate(
            [
                np.where(real, (-qb - root) / (2.0 * qa), np.inf),
                np.where(real, (-qb + root) / (2.0 * qa), np.inf),
                np.where(qa == 0, -qc / qb, np.inf),  # a linear quadratic
                -a / da,
                -u / du,  # the cone's half with u > 0
            ]
        )
    roots = roots[np.isfinite(roots) & (roots > 0)]
    return float(roots.min()) if roots.size else np.inf


def _unholdable(k: int) -> Hold:
    nan = np.full(k, np.nan)
    return Hold(np.inf, nan, np.full((k, 2), np.nan), nan.copy())


class _Problem:
    """The balance equations ``E x = b`` over ``x = (n, w)`` (``w_i = (t1/mu, t2/mu,
    tau/mu_t)``, so the cones are ``||w_i|| <= s n_i``), parametrised on their null space
    ``x = x0 + Z y``."""

    def __init__(self, c: Contacts, force, moment, about, normal):
        k = c.count
        origin = np.zeros(3) if about is None else np.asarray(about, float)
        r = c.points - origin
        length = max(float(np.abs(r).max()), 1e-12)  # torque rows in N (conditioning)
        scale = max(float(np.abs(c.pad_force).max()), 1e-12)  # rows in units of the pads
        npad = c.pad_force.size
        fixed = normal is not None
        rows = 6 + (k if fixed else npad)
        e = np.zeros((rows, 4 * k))
        t1, t2 = c.tangents[:, 0], c.tangents[:, 1]
        zero = np.zeros((k, 3))
        columns = (
            (np.arange(k), c.normals, zero),
            (k + 3 * np.arange(k), c.mu[:, None] * t1, zero),
            (k + 3 * np.arange(k) + 1, c.mu[:, None] * t2, zero),
            (k + 3 * np.arange(k) + 2, zero, c.mu_torsion[:, None] * c.normals),
        )
        for col, f, tau in columns:  # force f and moment tau per unit of the variable
            e[0:3, col] = f.T
            e[3:6, col] = (np.cross(r, f) + tau).T / length
        load = [-np.asarray(force, float), -np.asarray(moment, float) / length]
        if fixed:
            e[6 + np.arange(k), np.arange(k)] = 1.0
            load.append(np.asarray(normal, float).reshape(k))
        else:
            e[6 + c.pad, np.arange(k)] = 1.0
            load.append(c.pad_force)
        b = np.concatenate(load)
        e, b = e / scale, b / scale
        self.k, self.contacts, self.scale = k, c, scale
        x, *_ = np.linalg.lstsq(e, b, rcond=None)
        self.balanced = bool(np.abs(e @ x - b).max() <= BALANCE_TOL * max(1.0, np.abs(b).max()))
        _, sv, vt = np.linalg.svd(e)
        rank = int((sv > 1e-12 * sv[0]).sum())
        zmat = vt[rank:].T  # null space of E, (4k, m)
        # start from each pad's force spread evenly, moved onto the affine set
        even = np.zeros(4 * k)
        if fixed:
            even[:k] = np.asarray(normal, float).reshape(k)
        else:
            count = np.bincount(c.pad, minlength=npad)
            even[:k] = c.pad_force[c.pad] / count[c.pad]
        self.x0 = even + np.linalg.lstsq(e, b - e @ even, rcond=None)[0]
        m = zmat.shape[1]
        self.m = m
        self.start = np.zeros(m)
        # the affine maps v = (y, z) -> n_i and -> w_i (per unit force: divided by scale)
        self.n0 = self.x0[:k] / scale
        self.w0 = self.x0[k:].reshape(k, 3) / scale
        self.zn = np.concatenate([zmat[:k], np.zeros((k, 1))], axis=1) / scale  # (k, m+1)
        self.zw = np.concatenate([zmat[k:].reshape(k, 3, m), np.zeros((k, 3, 1))], axis=2)
        self.zw /= scale
        self.ez = np.zeros(m + 1)
        self.ez[m] = 1.0

    def _parts(self, y):
        """n (k,) and w (k, 3) in unit forces at y (m,)."""
        return self.n0 + self.zn[:, :-1] @ y, self.w0 + self.zw[:, :, :-1] @ y

    def use(self, y) -> float:
        n, w = self._parts(y)
        norm_w = np.sqrt((w * w).sum(axis=1))
        if np.any(n <= 0):
            return np.inf
        return float((norm_w / n).max())

    def max_slack(
        self, s: float, y0: np.ndarray, weight: np.ndarray, normal_slack: bool
    ) -> tuple[float, float, np.ndarray]:
        """``(z, z_max, y)``: a common slack ``z`` of the cones ``||w_i|| <= s n_i - z c_i``
        (``c`` = ``weight``) and, with ``normal_slack``, of ``n_i >= z`` (else ``n_i > 0``),
        reached at ``y``, and ``z_max`` (``z`` plus the barrier's gap ``nu / t``) above
        which there is none; a barrier method from ``y0`` to a gap below ``_GAP_TOL``."""
        k, m = self.k, self.m
        c = np.asarray(weight, float)
        ez = self.ez
        du = s * self.zn - c[:, None] * ez  # d u_i / dv, (k, m+1)
        da = self.zn - (ez if normal_slack else 0.0)  # d a_i / dv
        jac = np.concatenate([du[:, None, :], self.zw], axis=1).reshape(4 * k, m + 1)
        q0 = np.concatenate([s * self.n0[:, None], self.w0], axis=1).reshape(4 * k)
        n, w = self._parts(y0)
        room = (s * n - np.sqrt((w * w).sum(axis=1))) / c
        z0 = min(room.min(), n.min()) if normal_slack else room.min()
        v = np.concatenate([y0, [z0 - 1e-6 * max(1.0, abs(z0))]])
        if not normal_slack and n.min() <= 0:
            raise ValueError("max_slack: a start with every normal force > 0 is needed")
        nu = 3.0 * k
        t = nu / max(abs(v[m]), 1e-2)  # a first gap of the start's slack
        eye = np.eye(3)[None]
        rows = np.arange(4 * k).reshape(k, 4)
        a0 = self.n0
        while True:
            for _ in range(_NEWTON_STEPS):
                q = (q0 + jac @ v).reshape(k, 4)
                u, w = q[:, 0], q[:, 1:]
                a = a0 + da @ v
                ww = (w * w).sum(axis=1)
                d = u * u - ww
                d2 = d * d
                g = np.concatenate([(-2.0 * u / d)[:, None], 2.0 * w / d[:, None]], axis=1)
                h4 = np.empty((k, 4, 4))
                h4[:, 0, 0] = 2.0 * (u * u + ww) / d2
                h4[:, 0, 1:] = h4[:, 1:, 0] = -4.0 * u[:, None] * w / d2[:, None]
                h4[:, 1:, 1:] = (
                    2.0 * eye / d[:, None, None]
                    + 4.0 * (w[:, :, None] * w[:, None, :]) / d2[:, None, None]
                )
                block = np.zeros((4 * k, 4 * k))
                block[rows[:, :, None], rows[:, None, :]] = h4
                grad = -t * ez + jac.T @ g.reshape(4 * k) - da.T @ (1.0 / a)
                hess = jac.T @ block @ jac + (da / (a * a)[:, None]).T @ da
                try:
                    step = -np.linalg.solve(hess, grad)
                except np.linalg.LinAlgError:
                    step = -np.linalg.lstsq(hess, grad, rcond=None)[0]
                decrement = float(-grad @ step)
                if not decrement > 1e-14:
                    break
                dq = (jac @ step).reshape(k, 4)
                h = min(1.0, 0.99 * _max_step(u, w, a, dq[:, 0], dq[:, 1:], da @ step))
                f0 = -t * v[m] - np.log(d).sum() - np.log(a).sum()
                vt = v
                for _ in range(40):  # Armijo backtracking inside the domain
                    vt = v + h * step
                    qt = (q0 + jac @ vt).reshape(k, 4)
                    ut, at = qt[:, 0], a0 + da @ vt
                    dt = ut * ut - (qt[:, 1:] ** 2).sum(axis=1)
                    if dt.min() > 0 and at.min() > 0 and ut.min() > 0:
                        ft = -t * vt[m] - np.log(dt).sum() - np.log(at).sum()
                        if ft <= f0 - 0.25 * h * decrement:
                            break
                    h *= 0.5
                else:  # no descent left at this weight: round-off
                    break
                v = vt
                if decrement < _DECREMENT_TOL:
                    break
            if normal_slack and v[m] > 0:  # a point strictly inside is all phase 1 needs
                return float(v[m]), np.inf, v[:m]
            if nu / t < _GAP_TOL:
                return float(v[m]), float(v[m] + nu / t), v[:m]
            t *= _T_GROWTH

    def hold(self, y) -> Hold:
        """The contact forces of ``y`` in N (and N m), and its cone use."""
        c = self.contacts
        n, w = self._parts(y)
        scale = self.scale
        return Hold(
            self.use(y),
            n * scale,
            w[:, :2] * c.mu[:, None] * scale,
            w[:, 2] * c.mu_torsion * scale,
        )
