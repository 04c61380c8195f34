"""Flock metrics computed from recorded states and executed motions.

Every function here is pure. Sampled quantities take arrays whose last axis is space and
whose second-to-last axis runs over the N boids, so a single state ``(N, d)`` gives a scalar
and a recording ``(T, N, d)`` gives a time series ``(T,)``. Quantities that must not be
sampled -- the smallest distance between two boids and the collisions -- are computed
exactly along the executed motions, given as polynomial pieces, with
:mod:`primitives.polynomial`.

A *motion* is a pair ``(breaks, coeffs)``: ``breaks`` of shape (M + 1,) increasing, and
``coeffs`` of shape (M, m + 1, d), the ascending position coefficients of piece ``q`` in the
local time ``tau = t - breaks[q]`` (the layout of ``Trajectory.polynomial_pieces()``).

Only :func:`flock_radius` (shapely) assumes the plane.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from scipy.spatial import cKDTree

from primitives import pieces as pc
from primitives import polynomial as poly
from primitives.tolerances import FEASIBILITY_ATOL, instant_tol
from primitives.validation import finite_array, nonnegative_scalar, points, positive_scalar

from .neighbourhoods import largest_component_size, neighbourhood_centres

__all__ = [
    "SPEED_ATOL",
    "CONTACT_ATOL",
    "DEFAULT_WINDOWS",
    "polarization",
    "velocity_correlation",
    "velocity_dispersion",
    "speed_spread",
    "nearest_distance",
    "Contact",
    "ContactReport",
    "exact_contacts",
    "displacement_bound",
    "task_constraint",
    "task_violation",
    "connectivity",
    "energy_per_boid",
    "cumulative_energy",
    "flock_radius",
    "compute_metrics",
]

#: A velocity shorter than this (m/s) has no direction: it adds nothing to the polarization
#: and the velocity correlation.
SPEED_ATOL: float = 1e-12

#: A collision is a time interval on which ``|p_i - p_j| < 2R - CONTACT_ATOL`` (metres), so
#: motion that exactly tracks the safety circle ``|p_i - p_j| = 2R`` is not counted.
CONTACT_ATOL: float = 1e-7

#: Number of pruning windows :func:`exact_contacts` uses when it is given no time grid.
DEFAULT_WINDOWS: int = 256


# ---------------------------------------------------------------------------------------
# sampled alignment and spread
# ---------------------------------------------------------------------------------------
def _unit(v: np.ndarray) -> np.ndarray:
    speed = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(speed > SPEED_ATOL, v / np.where(speed > SPEED_ATOL, speed, 1.0), 0.0)


def _scalar_or_series(x: np.ndarray):
    return float(x) if np.ndim(x) == 0 else x


def polarization(velocities):
    """Polarization ``|(1/N) sum_i v_i / |v_i||``.

    Parameters
    ----------
    velocities : array, shape (N, d) or (T, N, d)

    Returns
    -------
    float, or array of shape (T,)
        1 for an aligned flock, near 0 for random headings. A boid slower than
        :data:`SPEED_ATOL` contributes a zero vector (but still counts in N).
    """
    v = points("velocities", velocities, series=True)
    return _scalar_or_series(np.linalg.norm(_unit(v).mean(axis=-2), axis=-1))


def velocity_correlation(velocities, *, connected: bool = False):
    """Mean pairwise velocity correlation.

    With ``connected=False`` (default) this is the velocity-correlation order parameter of
    Vasarhelyi et al., "Optimized flocking of autonomous drones in confined environments",
    Science Robotics 3(20), eaat3536 (2018), at one instant (their phi_corr before its time
    average)::

        (1 / (N (N - 1))) * sum_i sum_{j != i} v_i . v_j / (|v_i| |v_j|)

    With ``connected=True`` the velocities are taken relative to the flock mean
    ``v_mean = (1/N) sum_i v_i`` first (the fluctuations ``v_i - v_mean``), which removes
    the common motion and measures whether the deviations are aligned.

    The double sum is evaluated as ``(|sum_i e_i|^2 - sum_i |e_i|^2) / (N (N - 1))`` with
    ``e_i`` the unit vectors, so the cost is O(N). Vectors shorter than :data:`SPEED_ATOL`
    count as zero.

    Parameters
    ----------
    velocities : array, shape (N, d) or (T, N, d), N >= 2
    connected : bool

    Returns
    -------
    float in [-1/(N-1), 1], or array of shape (T,)
    """
    v = points("velocities", velocities, min_points=2, series=True)
    n = v.shape[-2]
    if connected:
        v = v - v.mean(axis=-2, keepdims=True)
    e = _unit(v)
    total = np.sum(e.sum(axis=-2) ** 2, axis=-1)
    self_terms = np.sum(e**2, axis=(-1, -2))
    return _scalar_or_series((total - self_terms) / (n * (n - 1)))


def velocity_dispersion(velocities):
    """Velocity dispersion ``(1/N) sum_i |v_i - v_mean|^2`` (m^2/s^2).

    Parameters
    ----------
    velocities : array, shape (N, d) or (T, N, d)

    Returns
    -------
    float, or array of shape (T,)
    """
    v = points("velocities", velocities, series=True)
    dev = v - v.mean(axis=-2, keepdims=True)
    return _scalar_or_series(np.mean(np.sum(dev**2, axis=-1), axis=-1))


def speed_spread(velocities):
    """Spread of the speeds, ``max_i |v_i| - min_i |v_i|`` (m/s).

    Parameters
    ----------
    velocities : array, shape (N, d) or (T, N, d)

    Returns
    -------
    float, or array of shape (T,)
    """
    s = np.linalg.norm(points("velocities", velocities, series=True), axis=-1)
    return _scalar_or_series(s.max(axis=-1) - s.min(axis=-1))


def nearest_distance(positions):
    """Smallest pairwise distance at each sample (KD-tree, O(N log N) per sample).

    This is the sampled value; :func:`exact_contacts` gives the exact minimum along the
    motion between samples.

    Parameters
    ----------
    positions : array, shape (N, d) or (T, N, d), N >= 2

    Returns
    -------
    float, or array of shape (T,)
    """
    p = points("positions", positions, min_points=2, series=True)
    stack = p.reshape((-1,) + p.shape[-2:])
    out = np.empty(stack.shape[0])
    for t, pts in enumerate(stack):
        dist, _ = cKDTree(pts).query(pts, k=2)
        out[t] = dist[:, 1].min()
    return _scalar_or_series(out.reshape(p.shape[:-2]))


# ---------------------------------------------------------------------------------------
# exact distances along polynomial motion
# ---------------------------------------------------------------------------------------
def _motions(motions: Sequence[pc.Pieces]) -> list[pc.Pieces]:
    if isinstance(motions, np.ndarray | str) or not isinstance(motions, Sequence):
        raise TypeError(f"motions must be a sequence of (breaks, coeffs) pairs, got "
                        f"{type(motions).__name__}")
    out = []
    dim = None
    for i, item in enumerate(motions):
        try:
            breaks, coeffs = item
        except (TypeError, ValueError) as exc:
            raise TypeError(f"motions[{i}] must be a (breaks, coeffs) pair, got "
                            f"{type(item).__name__}") from exc
        b = finite_array(f"motions[{i}] breaks", breaks, ndim=1)
        c = finite_array(f"motions[{i}] coeffs", coeffs, ndim=3)
        if b.shape[0] < 2 or c.shape[0] != b.shape[0] - 1 or c.shape[1] < 1:
            raise ValueError(f"motions[{i}] must have breaks (M+1,) and coeffs (M, m+1, d), "
                             f"got shapes {b.shape} and {c.shape}")
        if np.any(np.diff(b) <= 0.0):
            raise ValueError(f"motions[{i}] breaks must be strictly increasing, got {b!r}")
        if dim is None:
            dim = c.shape[2]
        elif c.shape[2] != dim:
            raise ValueError(f"motions[{i}] has dimension {c.shape[2]}, expected {dim}")
        out.append((b, c))
    if len(out) < 2:
        raise ValueError(f"motions must hold at least 2 boids, got {len(out)}")
    return out


def displacement_bound(motion: pc.Pieces, grid: np.ndarray, vref: np.ndarray) -> np.ndarray:
    """Bound on ``|p(t) - p(a_w) - vref_w (t - a_w)|`` over every window: shape (K,).

    Parameters
    ----------
    motion : (breaks (M + 1,), coeffs (M, m + 1, d))
    grid : array, shape (K + 1,)
        Window boundaries ``a_0 < a_1 < ...`` inside the motion's span.
    vref : array, shape (K, d)
        A reference velocity per window (for example the flock's mean velocity).

    The window is cut at the motion's breakpoints; on each cut piece re-expanded at its
    start ``s`` with length ``L`` the deviation is at most
    ``|p'(s) - vref| L + sum_{k>=2} |c_k(s)| L^k`` and the bounds add up along the window.
    Subtracting the common velocity ``vref`` makes a flock that moves together prune as
    tightly as one at rest.
    """
    breaks = motion[0]
    inner = breaks[(breaks > grid[0]) & (breaks < grid[-1])]
    cuts = np.union1d(grid, inner)
    s, length = cuts[:-1], np.diff(cuts)
    taylor = pc.taylor_at(pc.Pieces(*motion), s, s + 0.5 * length)
    win = np.clip(np.searchsorted(grid, s, side="right") - 1, 0, grid.shape[0] - 2)
    bound = np.linalg.norm(taylor[:, 1] - vref[win], axis=1) * length
    for k in range(2, taylor.shape[1]):
        bound = bound + np.linalg.norm(taylor[:, k], axis=1) * length**k
    return np.bincount(win, weights=bound, minlength=grid.shape[0] - 1)


@dataclass(frozen=True, slots=True)
class Contact:
    """One collision: boids ``i < j`` closer than ``2R - CONTACT_ATOL`` on ``[start, end]``.

    ``depth`` is the smallest distance reached on the interval, at time ``time``.
    """

    i: int
    j: int
    start: float
    end: float
    depth: float
    time: float


@dataclass(frozen=True, slots=True)
class ContactReport:
    """Exact smallest distances and collisions along the executed motion.

    Attributes
    ----------
    min_distance : float
        ``min_t min_{i<j} |p_i(t) - p_j(t)|`` over the common time span.
    time : float
        When it occurs.
    pair : tuple of int
        ``(i, j)``, ``i < j``, the boids that come closest.
    window_times : array, shape (K + 1,)
        The pruning windows' boundaries.
    window_min : array, shape (K,)
        Exact smallest pairwise distance inside each window.
    contacts : tuple of Contact
        Every collision interval, sorted by start time; an interval that crosses piece or
        window boundaries is one contact.
    checked_pairs : int
        How many (pair, window) combinations survived the pruning and were solved exactly.
    """

    min_distance: float
    time: float
    pair: tuple[int, int]
    window_times: np.ndarray
    window_min: np.ndarray
    contacts: tuple[Contact, ...]
    checked_pairs: int

    @property
    def n_collisions(self) -> int:
        """Number of collision intervals."""
        return len(self.contacts)

    @property
    def n_colliding_pairs(self) -> int:
        """Number of distinct pairs that collide at least once."""
        return len({(c.i, c.j) for c in self.contacts})


def _pair_window(mi: pc.Pieces, mj: pc.Pieces, a: float, b: float, level: float | None):
    """Exact minimum of |p_i - p_j| on [a, b] and the sub-intervals below ``level``.

    Returns ``(distance, time, below)`` with ``below`` a list of
    ``[start, end, smallest squared distance, its time]`` entries.
    """
    cuts, ci, cj = pc.merged(pc.Pieces(*mi), pc.Pieces(*mj), a, b)
    dist = pc.sqnorm(ci - cj)
    best, best_t = np.inf, a
    below: list[list[float]] = []
    for s, e, q in zip(cuts[:-1].tolist(), cuts[1:].tolist(), dist, strict=True):
        length = e - s
        (vmin, tmin), _ = poly.extrema(q, 0.0, length)
        if vmin < best:
            best, best_t = vmin, s + tmin
        if level is None or vmin >= level:
            continue
        f = q.copy()
        f[0] -= level
        cand = np.concatenate(([0.0], poly.real_roots(f, 0.0, length), [length]))
        for lo, hi in zip(cand[:-1], cand[1:], strict=True):
            if hi - lo <= 0.0 or poly.polyval(f, 0.5 * (lo + hi)) >= 0.0:
                continue
            if lo <= tmin <= hi:
                depth, when = vmin, tmin
            else:
                (depth, when), _ = poly.extrema(q, lo, hi)
            if below and s + lo - below[-1][1] <= instant_tol(s):
                below[-1][1] = s + hi
                if depth < below[-1][2]:
                    below[-1][2:] = [depth, s + when]
            else:
                below.append([s + lo, s + hi, depth, s + when])
    return float(np.sqrt(max(best, 0.0))), float(best_t), below


def exact_contacts(motions: Sequence[pc.Pieces], R: float, *, windows=None,
                   atol: float = CONTACT_ATOL) -> ContactReport:
    """Exact smallest pairwise distance and every collision along polynomial motions.

    The common time span is cut into windows. In each window every boid's position at the
    window start and a bound on how far it can deviate inside the window from moving with
    the flock's mean velocity (from its pieces' Taylor coefficients) let a KD-tree keep only
    the pairs that can come closer than ``max(2R, d_w)``, where ``d_w`` is the smallest
    sampled distance at the window's ends. For those pairs the two motions are re-expanded
    onto their merged breakpoints (:func:`primitives.polynomial.taylor_shift`), and the
    squared distance, a polynomial, is minimised exactly
    (:func:`primitives.polynomial.extrema`); its crossings of ``(2R - atol)^2`` delimit the
    collisions (:func:`primitives.polynomial.real_roots`). So a contact between samples is
    found even when every sample is far apart, and the work per window is O(N log N) plus
    the surviving pairs.

    Parameters
    ----------
    motions : sequence of (breaks (M_i + 1,), coeffs (M_i, m_i + 1, d))
        Executed motion of every boid.
    R : float
        Boid radius; the safety distance is 2R.
    windows : int or array of shape (K + 1,), optional
        Pruning windows: a number of equal windows (default :data:`DEFAULT_WINDOWS`) or
        increasing window boundaries inside the common span (extended to cover it), for
        example the recording's sample times.
    atol : float
        Collision tolerance: a collision is an interval with distance ``< 2R - atol``.

    Returns
    -------
    ContactReport
    """
    mots = _motions(motions)
    R = positive_scalar("R", R)
    atol = nonnegative_scalar("atol", atol)
    t0 = max(float(b[0]) for b, _ in mots)
    t1 = min(float(b[-1]) for b, _ in mots)
    if not t1 > t0:
        raise ValueError(f"motions share no time interval: latest start {t0!r}, earliest end "
                         f"{t1!r}")
    if windows is None or isinstance(windows, int | np.integer):
        count = DEFAULT_WINDOWS if windows is None else int(windows)
        if count < 1:
            raise ValueError(f"windows must be >= 1, got {windows!r}")
        grid = np.linspace(t0, t1, count + 1)
    else:
        grid = finite_array("windows", windows, ndim=1)
        grid = grid[(grid > t0) & (grid < t1)]
        grid = np.unique(np.concatenate(([t0], grid, [t1])))
    taylor = [pc.taylor_at(pc.Pieces(*m), grid) for m in mots]
    samples = np.stack([tc[:, 0] for tc in taylor], axis=1)  # (K+1, N, d)
    vref = np.mean([tc[:-1, 1] for tc in taylor], axis=0)  # (K, d) mean velocity
    reach = np.stack([displacement_bound(m, grid, vref) for m in mots], axis=1)  # (K, N)
    # Windows in which a boid's motion is one polynomial: there its Taylor coefficients at
    # the window start describe the whole window, which gives a per-pair bound.
    m1 = max(tc.shape[1] for tc in taylor)
    coef = np.zeros((grid.shape[0], len(mots), m1, samples.shape[2]))
    single = np.empty((grid.shape[0] - 1, len(mots)), dtype=bool)
    for i, (tc, (b, _)) in enumerate(zip(taylor, mots, strict=True)):
        coef[:, i, : tc.shape[1]] = tc
        inside = np.searchsorted(b, grid[1:], "left") - np.searchsorted(b, grid[:-1], "right")
        single[:, i] = inside == 0
    sampled = np.atleast_1d(nearest_distance(samples))
    safety = 2.0 * R
    level = (safety - atol) ** 2 if safety > atol else None

    window_min = np.empty(grid.shape[0] - 1)
    best = (np.inf, t0, (0, 1))
    raw: dict[tuple[int, int], list[list[float]]] = {}  # [start, end, depth^2, time]
    checked = 0
    for w in range(grid.shape[0] - 1):
        a, b = float(grid[w]), float(grid[w + 1])
        upper = min(sampled[w], sampled[w + 1])
        rho = max(safety, upper)
        pts = samples[w]
        r = reach[w]
        pad = 1e-9 * (1.0 + rho)
        tree = cKDTree(pts)
        pairs = tree.query_pairs(rho + 2.0 * float(r.max()) + pad, output_type="ndarray")
        if pairs.size:
            gap = np.linalg.norm(pts[pairs[:, 0]] - pts[pairs[:, 1]], axis=1)
            pairs = pairs[gap - r[pairs[:, 0]] - r[pairs[:, 1]] <= rho + pad]
        if pairs.size:
            # |D(a + s)| >= min_s |D0 + D1 s| - sum_{k>=2} |Dk| L^k for a relative motion D
            # that is one polynomial on the window (both boids without a break inside).
            L = b - a
            both = single[w, pairs[:, 0]] & single[w, pairs[:, 1]]
            rel = coef[w, pairs[:, 0]] - coef[w, pairs[:, 1]]  # (P, m+1, d)
            bound = pc.segment_min(rel[:, 0], rel[:, 1], L)
            for k in range(2, m1):
                bound = bound - np.linalg.norm(rel[:, k], axis=1) * L**k
            pairs = pairs[~both | (bound <= rho + pad)]
        wmin = upper
        for i, j in pairs:
            i, j = (int(i), int(j)) if i < j else (int(j), int(i))
            checked += 1
            d, t, below = _pair_window(mots[i], mots[j], a, b, level)
            if d < wmin:
                wmin = d
            if d < best[0]:
                best = (d, t, (i, j))
            if below:
                chunks = raw.setdefault((i, j), [])
                for entry in below:
                    if chunks and entry[0] - chunks[-1][1] <= instant_tol(entry[0]):
                        chunks[-1][1] = max(chunks[-1][1], entry[1])
                        if entry[2] < chunks[-1][2]:
                            chunks[-1][2:] = entry[2:]
                    else:
                        chunks.append(list(entry))
        window_min[w] = wmin
    contacts = []
    for (i, j), chunks in raw.items():
        for lo, hi, depth2, when in chunks:
            contacts.append(Contact(i, j, float(lo), float(hi), float(np.sqrt(max(depth2, 0.0))),
                                    float(when)))
    contacts.sort(key=lambda c: (c.start, c.i, c.j))
    grid.flags.writeable = False
    window_min.flags.writeable = False
    return ContactReport(float(best[0]), float(best[1]), best[2], grid, window_min,
                         tuple(contacts), checked)


# ---------------------------------------------------------------------------------------
# task constraint, connectivity, energy, size
# ---------------------------------------------------------------------------------------
def task_constraint(positions, neighbours, D: float) -> np.ndarray:
    """Task-constraint values g_i = |p_i - c_i|^2 - D^2 at the samples.

    Parameters
    ----------
    positions : array, shape (N, d) or (T, N, d)
    neighbours : array of int, shape (N, k) or (T, N, k)
        The recorded neighbourhoods (c_i is the mean of the neighbours' positions).
    D : float
        Flocking radius.

    Returns
    -------
    array, shape (N,) or (T, N)
    """
    D = positive_scalar("D", D)
    p = points("positions", positions, series=True)
    c = neighbourhood_centres(p, neighbours)
    return np.sum((p - c) ** 2, axis=-1) - D**2


def task_violation(g, *, atol: float = FEASIBILITY_ATOL) -> tuple[np.ndarray, float]:
    """Largest g_i over the boids at each sample and the violated fraction of boid-time.

    Parameters
    ----------
    g : array, shape (T, N)
        As from :func:`task_constraint`.
    atol : float
        A value ``g_i <= atol`` counts as satisfied.

    Returns
    -------
    largest : array, shape (T,)
    fraction : float
        Share of the (sample, boid) entries with ``g_i > atol``.
    """
    g = finite_array("g", g, ndim=2)
    atol = nonnegative_scalar("atol", atol)
    return g.max(axis=1), float(np.mean(g > atol))


def connectivity(neighbours) -> np.ndarray:
    """Largest connected component of the undirected k-NN graph at each sample.

    Parameters
    ----------
    neighbours : array of int, shape (T, N, k)

    Returns
    -------
    array of int, shape (T,)
    """
    nb = np.asarray(neighbours)
    if nb.ndim != 3:
        raise ValueError(f"neighbours must have shape (T, N, k), got shape {nb.shape}")
    return largest_component_size(nb)


def _energy_rate(coeffs: np.ndarray) -> np.ndarray:
    """|u|^2 of every piece as scalar polynomials (ascending), shape (M, 2m - 3)."""
    return pc.sqnorm(pc.derivative(coeffs, 2))


def _integral(rate: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """``integral_0^tau rate`` row by row, shape (M,)."""
    return poly.rowval(pc.antiderivative(rate), tau)


def energy_per_boid(motions: Sequence[pc.Pieces]) -> np.ndarray:
    """Exact energy ``1/2 * integral |u|^2 dt`` of every motion (the planner's convention).

    Parameters
    ----------
    motions : sequence of N (breaks, coeffs)

    Returns
    -------
    array, shape (N,)
    """
    mots = _motions(motions)
    return np.array([0.5 * float(np.sum(_integral(_energy_rate(c), np.diff(b))))
                     for b, c in mots])


def cumulative_energy(motions: Sequence[pc.Pieces], times) -> np.ndarray:
    """Exact energy ``1/2 * integral_{t0}^{t} |u|^2`` spent by every boid up to ``times``.

    Parameters
    ----------
    motions : sequence of N (breaks, coeffs)
    times : array, shape (T,)
        Inside every motion's span (clipped to it).

    Returns
    -------
    array, shape (T, N)
    """
    mots = _motions(motions)
    t = finite_array("times", times, ndim=1)
    out = np.empty((t.shape[0], len(mots)))
    for i, (b, c) in enumerate(mots):
        rate = _energy_rate(c)
        full = np.concatenate(([0.0], np.cumsum(_integral(rate, np.diff(b)))))
        tt = np.clip(t, b[0], b[-1])
        idx = pc.locate(b, tt)
        part = _integral(rate[idx], tt - b[idx])
        out[:, i] = 0.5 * (full[idx] + part)
    return out


def flock_radius(positions):
    """Radius of the smallest circle enclosing the flock (shapely, planar).

    Parameters
    ----------
    positions : array, shape (N, 2) or (T, N, 2)

    Returns
    -------
    float, or array of shape (T,)
    """
    p = points("positions", positions, series=True)
    if p.shape[-1] != 2:
        raise ValueError(f"positions must be planar (last axis 2) for flock_radius, got shape "
                         f"{p.shape}")
    stack = p.reshape((-1,) + p.shape[-2:])
    with np.errstate(divide="ignore", invalid="ignore"):  # degenerate (coincident) flocks
        radius = shapely.minimum_bounding_radius(shapely.multipoints(stack))
    return _scalar_or_series(np.asarray(radius, dtype=float).reshape(p.shape[:-2]))


# ---------------------------------------------------------------------------------------
# everything at once
# ---------------------------------------------------------------------------------------
def _floats(x) -> list[float]:
    return [float(v) for v in np.asarray(x, dtype=float).ravel()]


def compute_metrics(times, positions, velocities, neighbours, *, R: float, D: float,
                    motions: Sequence[pc.Pieces] | None = None, energy=None,
                    slack_cost=None) -> dict:
    """All flock metrics of one recording as a JSON-serialisable dict.

    Parameters
    ----------
    times : array, shape (T,)
    positions, velocities : array, shape (T, N, d)
    neighbours : array of int, shape (T, N, k)
        Neighbourhoods in force at each sample.
    R, D : float
        Boid radius and flocking radius.
    motions : sequence of N (breaks, coeffs), optional
        Executed motions; with them the smallest distance and the collisions are exact and
        the energy is integrated exactly, without them they are sampled.
    energy : array, shape (N,), optional
        Energy per boid reported by the controller; used when ``motions`` is not given.
    slack_cost : float or array, optional
        Slack cost reported by the planner (passed through, summed if an array).

    Returns
    -------
    dict
        Time series (lists of T floats) ``polarization``, ``velocity_correlation``,
        ``velocity_dispersion``, ``speed_spread``, ``nearest_distance``, ``largest_g``,
        ``largest_component``, ``flock_radius``, ``cumulative_energy`` (flock total);
        summaries ``min_distance``, ``min_distance_time``, ``min_distance_pair``,
        ``min_distance_exact``, ``collisions``, ``colliding_pairs``, ``max_g``,
        ``violated_fraction``, ``energy_per_boid`` (list of N), ``energy_total``,
        ``slack_cost``, ``min_largest_component``, ``final_polarization``,
        ``mean_polarization``, ``mean_velocity_correlation``; and, when exact,
        ``window_min_distance`` (list of T - 1) and ``contacts`` (list of dicts).
    """
    R = positive_scalar("R", R)
    D = positive_scalar("D", D)
    t = finite_array("times", times, ndim=1)
    p = points("positions", positions, series=True)
    v = points("velocities", velocities, series=True)
    if p.ndim != 3 or p.shape != v.shape or p.shape[0] != t.shape[0]:
        raise ValueError(f"times, positions and velocities must have shapes (T,), (T, N, d), "
                         f"(T, N, d), got {t.shape}, {p.shape}, {v.shape}")
    nb = np.asarray(neighbours)
    if nb.shape[:2] != p.shape[:2]:
        raise ValueError(f"neighbours must have shape (T, N, k) = ({p.shape[0]}, {p.shape[1]}, "
                         f"k), got {nb.shape}")
    pol = np.atleast_1d(polarization(v))
    corr = np.atleast_1d(velocity_correlation(v))
    g = task_constraint(p, nb, D)
    largest_g, frac = task_violation(g)
    comp = connectivity(nb)
    near = np.atleast_1d(nearest_distance(p))
    out: dict = {
        "times": _floats(t),
        "polarization": _floats(pol),
        "velocity_correlation": _floats(corr),
        "velocity_dispersion": _floats(np.atleast_1d(velocity_dispersion(v))),
        "speed_spread": _floats(np.atleast_1d(speed_spread(v))),
        "nearest_distance": _floats(near),
        "largest_g": _floats(largest_g),
        "largest_component": [int(x) for x in comp],
        "max_g": float(largest_g.max()),
        "violated_fraction": frac,
        "min_largest_component": int(comp.min()),
        "final_polarization": float(pol[-1]),
        "mean_polarization": float(pol.mean()),
        "mean_velocity_correlation": float(corr.mean()),
    }
    if p.shape[-1] == 2:
        out["flock_radius"] = _floats(np.atleast_1d(flock_radius(p)))
    if motions is not None:
        report = exact_contacts(motions, R, windows=t)
        e = energy_per_boid(motions)
        cum = cumulative_energy(motions, t).sum(axis=1)
        out.update({
            "min_distance": report.min_distance,
            "min_distance_time": report.time,
            "min_distance_pair": [int(report.pair[0]), int(report.pair[1])],
            "min_distance_exact": True,
            "collisions": report.n_collisions,
            "colliding_pairs": report.n_colliding_pairs,
            "window_min_distance": _floats(report.window_min),
            "contacts": [{"i": c.i, "j": c.j, "start": c.start, "end": c.end,
                          "depth": c.depth, "time": c.time} for c in report.contacts],
        })
    else:
        w = int(np.argmin(near))
        pts = p[w]
        dist, idx = cKDTree(pts).query(pts, k=2)
        i = int(np.argmin(dist[:, 1]))
        pair = sorted((i, int(idx[i, 1])))
        below = near < 2.0 * R - CONTACT_ATOL
        e = None if energy is None else finite_array("energy", energy, shape=(p.shape[1],))
        cum = None
        out.update({
            "min_distance": float(near[w]),
            "min_distance_time": float(t[w]),
            "min_distance_pair": pair,
            "min_distance_exact": False,
            # sampled: count runs of consecutive samples below 2R
            "collisions": int(np.sum(below[1:] & ~below[:-1]) + int(below[0])),
            "colliding_pairs": None,
        })
    if e is None and energy is not None:
        e = finite_array("energy", energy, shape=(p.shape[1],))
    out["energy_per_boid"] = None if e is None else _floats(e)
    out["energy_total"] = None if e is None else float(np.sum(e))
    out["cumulative_energy"] = None if cum is None else _floats(cum)
    if slack_cost is None:
        out["slack_cost"] = None
    else:
        out["slack_cost"] = float(np.sum(finite_array("slack_cost", slack_cost)))
    return out
