"""Hypothesis strategies that build the claims' hypotheses directly, without filtering.

Every strategy constructs valid input by design: flocks whose boids never overlap (a
jittered lattice, a chain, a ring, separated clusters), neighbourhood switches placed at a
chosen instant (including exactly symmetric ones, built on a dyadic grid so that the sums of
Definition 2 agree in floating point), boids riding their task boundary, centre motions that
end in coasts, and velocity fields with equal speeds. Sizes follow the
:class:`~verification.profiles.Profile`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from hypothesis import strategies as st

from primitives.arcs import Coast, Cubic
from primitives.junctions import cubic_to_velocity
from primitives.trajectory import Trajectory

from .cases import (
    CoastScene,
    ConsensusFlock,
    Flock,
    FlockRun,
    PlanningCase,
    SpeedField,
    SwitchScene,
    TaskFlock,
)
from .profiles import Profile

__all__ = [
    "SWITCH_WINDOW",
    "dyadic",
    "vectors",
    "flock_positions",
    "flocks",
    "switch_scenes",
    "random_motion_scenes",
    "boundary_scenes",
    "coast_scenes",
    "speed_fields",
    "task_flocks",
    "consensus_flocks",
    "coasting",
    "planning_cases",
    "fixed_flock_runs",
]

#: Half-width (s) of the time window around a constructed switch. With the construction's
#: speed bounds no other distance order changes inside it.
SWITCH_WINDOW: float = 1.0 / 32.0

_BITS = 4  # dyadic grid 1/16: sums and differences of such numbers are exact in floats


def dyadic(lo: float, hi: float, bits: int = _BITS) -> st.SearchStrategy[float]:
    """Multiples of ``2**-bits`` in ``[lo, hi]`` (exact in binary floating point).

    Parameters
    ----------
    lo, hi : float
        Bounds of the interval (included when they are multiples of ``2**-bits``).
    bits : int
        Binary digits after the point.

    Returns
    -------
    SearchStrategy of float

    Examples
    --------
    >>> from hypothesis import find
    >>> from verification import strategies as vs
    >>> find(vs.dyadic(0.0, 1.0), lambda x: x > 0.3)
    0.3125
    >>> find(vs.dyadic(0.0, 1.0, bits=1), lambda x: x > 0.3)
    0.5
    """
    s = 2 ** bits
    return st.integers(int(np.ceil(lo * s)), int(np.floor(hi * s))).map(lambda n: n / s)


def vectors(lo: float, hi: float, bits: int = _BITS) -> st.SearchStrategy[np.ndarray]:
    """Planar dyadic vectors with both coordinates in ``[lo, hi]``.

    Parameters
    ----------
    lo, hi : float
        Bounds of both coordinates.
    bits : int
        Binary digits after the point (see :func:`dyadic`).

    Returns
    -------
    SearchStrategy of array, shape (2,)

    Examples
    --------
    >>> from hypothesis import find
    >>> from verification import strategies as vs
    >>> find(vs.vectors(-1.0, 1.0), lambda v: v[0] > 0.5 and v[1] < -0.5).tolist()
    [0.5625, -0.5625]
    """
    return st.tuples(dyadic(lo, hi, bits), dyadic(lo, hi, bits)).map(np.array)


def _nonzero_vectors(bound: float) -> st.SearchStrategy[np.ndarray]:
    """Dyadic vectors with coordinates in ``[-bound, bound]``, never zero (no filtering)."""
    s = 2 ** _BITS
    m = int(bound * s)
    return st.tuples(st.integers(1, m), st.integers(-m, m), st.integers(0, 3)).map(
        lambda t: _rot90(np.array([t[0] / s, t[1] / s]), t[2]))


def _rot90(v: np.ndarray, m: int) -> np.ndarray:
    for _ in range(m % 4):
        v = np.array([-v[1], v[0]])
    return v


@st.composite
def flock_positions(draw, n: int, R: float, layout: str | None = None) -> tuple[np.ndarray, str]:
    """Positions ``(n, 2)`` with every pair at least ``2R`` apart, and the layout's name.

    Layouts: ``grid`` (a jittered lattice with spacing ``s > 2R`` and jitter below
    ``(s - 2R)/2`` per axis: two cells differ in some axis by ``s``), ``chain`` (a jittered
    line), ``ring`` (a circle with chords above ``2R``), ``clusters`` (two lattices far apart).

    Parameters
    ----------
    n : int
        Number of boids, ``>= 1``.
    R : float
        Boid radius, ``> 0``.
    layout : {"grid", "chain", "ring", "clusters"} or None
        The layout; ``None`` draws one.

    Returns
    -------
    SearchStrategy of (array, shape (n, 2), str)

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> from verification import strategies as vs
    >>> from verification.profiles import PROFILES
    >>> from scipy.spatial.distance import pdist
    >>> @settings(max_examples=10, derandomize=True, database=None, deadline=None)
    ... @given(vs.flock_positions(5, 0.25))
    ... def check(drawn):
    ...     positions, layout = drawn
    ...     assert positions.shape == (5, 2) and layout in ("grid", "chain", "ring", "clusters")
    ...     assert pdist(positions).min() >= 2 * 0.25
    ...
    >>> check()
    """
    layout = layout or draw(st.sampled_from(["grid", "chain", "ring", "clusters"]))
    if layout in ("grid", "clusters"):
        s = 2 * R * draw(st.floats(1.05, 4.0))
        j = 0.5 * (s - 2 * R) * 0.999
        side = int(np.ceil(np.sqrt(n))) + draw(st.integers(0, 2))
        cells = draw(st.permutations(range(side * side)))[:n]
        base = np.array([[c % side, c // side] for c in cells], dtype=float) * s
        jit = np.array(draw(st.lists(st.floats(-j, j), min_size=2 * n, max_size=2 * n)))
        pts = base + jit.reshape(n, 2)
        if layout == "clusters" and n >= 2:
            cut = draw(st.integers(1, n - 1))
            shift = np.array([draw(st.floats(10.0, 1000.0)) * s * side, 0.0])
            pts[cut:] += shift
        return pts, layout
    if layout == "chain":
        s = 2 * R * draw(st.floats(1.05, 4.0))
        ys = np.array(draw(st.lists(st.floats(-3 * s, 3 * s), min_size=n, max_size=n)))
        gaps = np.array(draw(st.lists(st.floats(1.0, 3.0), min_size=n, max_size=n))) * s
        xs = np.cumsum(gaps)
        return np.stack([xs, ys], axis=1), layout
    # ring: n points on a circle whose neighbouring chords exceed 2R
    rho = R / np.sin(np.pi / n) * draw(st.floats(1.05, 4.0))
    phase = draw(st.floats(0.0, 2 * np.pi))
    dphi = 2 * np.pi / n
    wob = np.array(draw(st.lists(st.floats(-0.01, 0.01), min_size=n, max_size=n))) * dphi
    ang = phase + dphi * np.arange(n) + wob
    return np.stack([rho * np.cos(ang), rho * np.sin(ang)], axis=1), layout


@st.composite
def flocks(draw, profile: Profile, *, min_boids: int = 2, layout: str | None = None) -> Flock:
    """A safe flock state with random velocities.

    Parameters
    ----------
    profile : Profile
        ``profile.max_boids`` bounds the number of boids.
    min_boids : int
        Fewest boids drawn.
    layout : str or None
        Layout of :func:`flock_positions` (``None`` draws one).

    Returns
    -------
    SearchStrategy of verification.cases.Flock
        Positions ``(n, 2)``, velocities ``(n, 2)`` with coordinates in ``[-2, 2]``, the radius
        ``R`` in ``[0.05, 0.5]`` and the layout's name.

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> from verification import strategies as vs
    >>> from verification.profiles import PROFILES
    >>> from scipy.spatial.distance import pdist
    >>> @settings(max_examples=10, derandomize=True, database=None, deadline=None)
    ... @given(vs.flocks(PROFILES["ci"], min_boids=3))
    ... def check(flock):
    ...     n = flock.positions.shape[0]
    ...     assert 3 <= n <= PROFILES["ci"].max_boids and flock.velocities.shape == (n, 2)
    ...     assert pdist(flock.positions).min() >= 2 * flock.R
    ...
    >>> check()
    """
    n = draw(st.integers(min_boids, max(min_boids, profile.max_boids)))
    R = draw(st.floats(0.05, 0.5))
    pts, name = draw(flock_positions(n, R, layout))
    vel = np.array(draw(st.lists(st.floats(-2.0, 2.0), min_size=2 * n, max_size=2 * n)))
    return Flock(pts, vel.reshape(n, 2), R, name)


def coasting(positions: np.ndarray, velocities: np.ndarray, t0: float,
             t1: float) -> tuple[Trajectory, ...]:
    """Every boid coasting from its state at ``t0`` until ``t1``.

    Parameters
    ----------
    positions, velocities : array, shape (n, d)
        States at ``t0``.
    t0, t1 : float
        The interval of the coasts.

    Returns
    -------
    tuple of n Trajectory
        Not a strategy: a helper for the strategies and the claims.

    Examples
    --------
    >>> from verification import strategies as vs
    >>> motions = vs.coasting(np.zeros((2, 2)), np.array([[1.0, 0.0], [0.0, 1.0]]), 0.0, 2.0)
    >>> len(motions), motions[1].kinds, motions[1].position(2.0).tolist()
    (2, ('coast',), [0.0, 2.0])
    """
    return tuple(Trajectory([Coast(t0, t1, p, v)]) for p, v in zip(positions, velocities,
                                                                    strict=True))


def _coast_through(p_at0: np.ndarray, v: np.ndarray, h: float) -> Trajectory:
    """A coast on ``[-h, h]`` that is at ``p_at0`` at ``t = 0`` (exact for dyadic data)."""
    return Trajectory([Coast(-h, h, p_at0 - v * h, v)])


@st.composite
def _ring_members(draw, count: int, lo: float, hi: float):
    """``count`` (<= 2) points at radius in ``[lo, hi]``, on opposite sides, and velocities."""
    phi = draw(st.floats(0.0, 2 * np.pi))
    out = []
    for m in range(count):
        rho = draw(st.floats(lo, hi))
        ang = phi + np.pi * m
        w = np.array([draw(st.floats(-0.5, 0.5)), draw(st.floats(-0.5, 0.5))])
        out.append((rho * np.array([np.cos(ang), np.sin(ang)]), w))
    return out


@st.composite
def switch_scenes(draw, kinds: Sequence[str] = ("symmetric", "half-symmetric", "single")
                  ) -> SwitchScene:
    """A k-NN switch of boid 0 placed at ``t = 0``, built exactly.

    Boid 0 sits at ``c0``. The leaving boids O and the entering boids P are all at the same
    distance ``r = |e|`` from it at ``t = 0`` (a tie of the k-th and (k+1)-th distance):
    ``symmetric`` has ``O = {c0 + e, c0 - e}``, ``P = {c0 + f, c0 - f}`` with ``f`` the
    quarter turn of ``e`` and velocities with equal sums; ``half-symmetric`` the same
    positions but different velocity sums (c continuous, c' not); ``single`` one boid out and
    one in. O moves away from boid 0, P towards it, so ``N(0-) = S + O`` and
    ``N(0+) = S + P`` with S the stable neighbours (nearer than ``r - 1/2``); far boids stay
    beyond ``r + 1/2``. On the window ``[-SWITCH_WINDOW, SWITCH_WINDOW]`` nothing else
    changes order. Everything is at least ``2R`` apart at ``t = 0``.

    Parameters
    ----------
    kinds : sequence of {"symmetric", "half-symmetric", "single"}
        The constructions to draw from.

    Returns
    -------
    SearchStrategy of verification.cases.SwitchScene

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> from verification import strategies as vs
    >>> from verification.profiles import PROFILES
    >>> @settings(max_examples=5, derandomize=True, database=None, deadline=None)
    ... @given(vs.switch_scenes(kinds=("single",)))
    ... def check(scene):
    ...     assert scene.t_switch == 0.0 and len(scene.leaving) == len(scene.entering) == 1
    ...
    >>> check()
    """
    kind = draw(st.sampled_from(list(kinds)))
    R = draw(dyadic(1 / 16, 3 / 16))
    c0 = draw(vectors(-4, 4))
    v0 = draw(vectors(-1, 1))
    e = np.array([draw(dyadic(2, 4)), draw(dyadic(-2, 2))])
    e = _rot90(e, draw(st.integers(0, 3)))
    f = _rot90(e, 1)
    r = float(np.sqrt(e @ e))
    a, b = draw(dyadic(1 / 4, 1)), draw(dyadic(1 / 4, 1))
    q = draw(vectors(-1 / 8, 1 / 8))
    if kind == "single":
        tie = [(e, a * e + q), (f, -b * f + q)]
        n_out = 1
    else:
        q2 = q if kind == "symmetric" else q + draw(_nonzero_vectors(1 / 8))
        tie = [(e, a * e + q), (-e, -a * e + q), (f, -b * f + q2), (-f, b * f + q2)]
        n_out = 2
    n_stable = draw(st.integers(0, 2))
    n_far = draw(st.integers(0, 2))
    stable = draw(_ring_members(n_stable, 1.0, r - 0.5))
    far = draw(_ring_members(n_far, r + 0.5, r + 2.0))
    h = SWITCH_WINDOW
    motions = [_coast_through(c0, v0, h)]
    for off, w in stable:
        motions.append(_coast_through(c0 + off, v0 + w, h))
    first_tie = len(motions)
    for off, w in tie:
        motions.append(_coast_through(c0 + off, v0 + w, h))
    for off, w in far:
        motions.append(_coast_through(c0 + off, v0 + w, h))
    leaving = tuple(range(first_tie, first_tie + n_out))
    entering = tuple(range(first_tie + n_out, first_tie + 2 * n_out))
    return SwitchScene(tuple(motions), 0, n_stable + n_out, kind, 0.0, leaving, entering, R)


@st.composite
def random_motion_scenes(draw, profile: Profile) -> SwitchScene:
    """A safe flock at ``t = 0`` whose boids coast or follow a cubic then coast on ``[0, 2]``.

    Whatever k-NN switches boid 0 undergoes are found by the exact schedule.

    Parameters
    ----------
    profile : Profile
        ``profile.max_boids`` bounds the number of boids.

    Returns
    -------
    SearchStrategy of verification.cases.SwitchScene
        ``t_switch`` is ``None``: the switches are whatever the motions produce.

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> from verification import strategies as vs
    >>> from verification.profiles import PROFILES
    >>> @settings(max_examples=5, derandomize=True, database=None, deadline=None)
    ... @given(vs.random_motion_scenes(PROFILES["ci"]))
    ... def check(scene):
    ...     assert scene.t_switch is None and 1 <= scene.k < len(scene.motions)
    ...     assert all(m.t0 == 0.0 and m.t1 == 2.0 for m in scene.motions)
    ...
    >>> check()
    """
    fl = draw(flocks(profile, min_boids=3, layout=draw(st.sampled_from(["grid", "chain"]))))
    n = fl.positions.shape[0]
    k = draw(st.integers(1, n - 1))
    T = 2.0
    motions = []
    for i in range(n):
        p, v = fl.positions[i], fl.velocities[i]
        if draw(st.booleans()):
            ta = draw(st.floats(0.1, 1.9))
            u0 = np.array([draw(st.floats(-2, 2)), draw(st.floats(-2, 2))])
            jerk = np.array([draw(st.floats(-2, 2)), draw(st.floats(-2, 2))])
            cub = Cubic(0.0, ta, p, v, u0, jerk)
            motions.append(Trajectory([cub, Coast(ta, T, cub.position(ta),
                                                  cub.velocity(ta))]))
        else:
            motions.append(Trajectory([Coast(0.0, T, p, v)]))
    return SwitchScene(tuple(motions), 0, k, "random", None, (), (), fl.R)


@st.composite
def boundary_scenes(draw, kinds: Sequence[str] = ("chord", "generic")) -> SwitchScene:
    """Boid 0 riding its task boundary (``|p - c| = D``, ``v = c'``) into a k-NN switch at 0.

    One neighbour leaves and one enters at ``t = 0`` at the same distance ``r`` (a tie);
    ``k - 1 >= 1`` stable neighbours stay. Before the switch boid 0 moves exactly as the
    task-tracking arc ``p = c + s`` (everyone coasts, so ``c`` is linear and ``u = c'' = 0``);
    ``D = |s|``.

    ``chord``: the stable neighbours' offsets sum to a vector on the x-axis and the entering
    boid is the mirror image of the leaving one in that axis, with equal velocities. Then
    ``|p - c(0+)| = |p - c(0-)|`` although ``c`` jumps (a chord of the circle): the switch is
    not symmetric. ``generic``: the entering boid is the leaving one turned a quarter turn,
    stable offsets at random.

    Parameters
    ----------
    kinds : sequence of {"chord", "generic"}
        The constructions to draw from.

    Returns
    -------
    SearchStrategy of verification.cases.SwitchScene
        With ``D`` set to the boid's distance from its centre before the switch.

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> from verification import strategies as vs
    >>> from verification.profiles import PROFILES
    >>> @settings(max_examples=5, derandomize=True, database=None, deadline=None)
    ... @given(vs.boundary_scenes())
    ... def check(scene):
    ...     boid, others = scene.motions[0], scene.motions[1:scene.k + 1]
    ...     c = np.mean([m.position(-0.01) for m in others], axis=0)
    ...     assert abs(np.linalg.norm(boid.position(-0.01) - c) - scene.D) < 1e-9
    ...
    >>> check()
    """
    kind = draw(st.sampled_from(list(kinds)))
    R = draw(dyadic(1 / 16, 3 / 16))
    c0 = draw(vectors(-4, 4))
    n_stable = draw(st.integers(1, 2))
    beta = draw(dyadic(1 / 4, 1))
    if kind == "chord":
        o = np.array([draw(dyadic(-2, 2)), draw(dyadic(2, 3))])
        r = float(np.sqrt(o @ o))
        pin = np.array([o[0], -o[1]])
        w_out = w_in = np.array([0.0, beta])
        if n_stable == 1:
            stable = [np.array([draw(dyadic(1, r - 0.5)) * draw(st.sampled_from([-1, 1])),
                                0.0])]
        else:  # offsets (x1, y) and (x2, -y): their sum lies on the x-axis; |offset| >= 1
            y = draw(dyadic(1, 5 / 4))
            xm = float(np.sqrt((r - 0.5) ** 2 - y * y))
            stable = [np.array([draw(dyadic(-xm, xm)), y]),
                      np.array([draw(dyadic(-xm, xm)), -y])]
    else:
        o = np.array([draw(dyadic(2, 4)), draw(dyadic(-2, 2))])
        o = _rot90(o, draw(st.integers(0, 3)))
        pin = _rot90(o, 1)
        r = float(np.sqrt(o @ o))
        a, b = draw(dyadic(1 / 4, 1)), draw(dyadic(1 / 4, 1))
        q = draw(vectors(-1 / 8, 1 / 8))
        w_out, w_in = a * o + q, -b * pin + q
        stable = [off for off, _ in draw(_ring_members(n_stable, 1.0, r - 0.5))]
    k = n_stable + 1
    vs = [draw(vectors(-1 / 2, 1 / 2)) for _ in range(n_stable)]
    # v_i = c'(0-) = (sum v_S + v_i + w_out) / k  =>  v_i = (sum v_S + w_out) / (k - 1)
    v0 = (np.sum(vs, axis=0) + w_out) / (k - 1)
    h = SWITCH_WINDOW
    motions = [_coast_through(c0, v0, h)]
    for off, v in zip(stable, vs, strict=True):
        motions.append(_coast_through(c0 + off, v, h))
    motions.append(_coast_through(c0 + o, v0 + w_out, h))
    motions.append(_coast_through(c0 + pin, v0 + w_in, h))
    D = float(np.linalg.norm(np.sum(stable, axis=0) + o) / k)
    return SwitchScene(tuple(motions), 0, k, kind, 0.0, (k,), (k + 1,), R, D)


@st.composite
def coast_scenes(draw, kinds: Sequence[str] = ("free", "matched")) -> CoastScene:
    """Lemma 3's hypotheses: boid coasting inside its circle, faster than its centre at 0.

    k neighbours each change velocity with constant control over ``[0, T_j]``
    (:func:`primitives.junctions.cubic_to_velocity`) and then coast; ``matched`` makes their
    final velocities average exactly to the boid's. The boid's velocity is
    ``c'(0) + delta`` with ``delta . c'(0) >= 0``, ``delta != 0``, hence ``|v| > |c'(0)|``;
    it starts at ``c(0) + s0`` with ``D = |s0| + margin``.

    Parameters
    ----------
    kinds : sequence of {"free", "matched"}
        The constructions to draw from.

    Returns
    -------
    SearchStrategy of verification.cases.CoastScene

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> from verification import strategies as vs
    >>> from verification.profiles import PROFILES
    >>> @settings(max_examples=5, derandomize=True, database=None, deadline=None)
    ... @given(vs.coast_scenes())
    ... def check(scene):
    ...     c = np.mean([n.position(0.0) for n in scene.neighbours], axis=0)
    ...     cdot = np.mean([n.velocity(0.0) for n in scene.neighbours], axis=0)
    ...     assert np.linalg.norm(scene.boid.position(0.0) - c) < scene.D
    ...     assert np.linalg.norm(scene.boid.velocity(0.0)) > np.linalg.norm(cdot)
    ...
    >>> check()
    """
    kind = draw(st.sampled_from(list(kinds)))
    k = draw(st.integers(1, 4))
    q = [draw(vectors(-3, 3)) for _ in range(k)]
    v_init = [draw(vectors(-1, 1)) for _ in range(k)]
    cdot = np.mean(v_init, axis=0)
    delta = draw(_nonzero_vectors(1))
    if delta @ cdot < 0:
        delta = -delta
    v0 = cdot + delta
    if kind == "matched":
        v_fin = [draw(vectors(-1, 1)) for _ in range(k - 1)]
        v_fin.append(k * v0 - np.sum(v_fin, axis=0) if v_fin else v0.copy())
    else:
        v_fin = [draw(vectors(-1, 1)) for _ in range(k)]
    Ts = [draw(dyadic(1 / 4, 3)) for _ in range(k)]
    t_end = max(Ts) + 1.0
    neighbours = []
    for j in range(k):
        cub = cubic_to_velocity(0.0, q[j], v_init[j], Ts[j], v_fin[j])
        neighbours.append(Trajectory([cub, Coast(Ts[j], t_end, cub.position(Ts[j]),
                                                 cub.velocity(Ts[j]))]))
    s0 = draw(vectors(-1, 1))
    D = float(np.sqrt(s0 @ s0)) + draw(dyadic(1 / 8, 2))
    p0 = np.mean(q, axis=0) + s0
    return CoastScene(Trajectory([Coast(0.0, t_end, p0, v0)]), tuple(neighbours), D, kind)


@st.composite
def speed_fields(draw, profile: Profile,
                 kinds: Sequence[str] = ("equal-speeds", "consensus")) -> SpeedField:
    """Velocities with ``|v_i| = |c_i'|`` for every boid on a connected fixed topology.

    ``equal-speeds``: k = 1, boids 0 and 1 each other's neighbour and every later boid's
    neighbour an earlier boid (connected); every velocity a quarter-turn multiple of one
    vector, so all speeds are equal and ``|c_i'| = |v_{N_i}| = |v_i|`` exactly.
    ``consensus``: any k, every boid the same velocity.

    Parameters
    ----------
    profile : Profile
        ``profile.max_boids`` bounds the number of boids.
    kinds : sequence of {"equal-speeds", "consensus"}
        The constructions to draw from.

    Returns
    -------
    SearchStrategy of verification.cases.SpeedField
        Velocities ``(n, 2)`` and the fixed neighbour table ``(n, k)``.

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> from verification import strategies as vs
    >>> from verification.profiles import PROFILES
    >>> @settings(max_examples=5, derandomize=True, database=None, deadline=None)
    ... @given(vs.speed_fields(PROFILES["ci"]))
    ... def check(field):
    ...     speeds = np.linalg.norm(field.velocities, axis=1)
    ...     centre_speeds = np.linalg.norm(field.velocities[field.neighbours].mean(axis=1), axis=1)
    ...     assert np.allclose(speeds, centre_speeds)
    ...
    >>> check()
    """
    kind = draw(st.sampled_from(list(kinds)))
    n = draw(st.integers(2, max(2, profile.max_boids)))
    base = draw(_nonzero_vectors(2))
    if kind == "equal-speeds":
        table = [[1], [0]] + [[draw(st.integers(0, j - 1))] for j in range(2, n)]
        vel = [_rot90(base, draw(st.integers(0, 3))) for _ in range(n)]
    else:
        k = draw(st.integers(1, n - 1))
        table = [sorted(draw(st.permutations([j for j in range(n) if j != i]))[:k])
                 for i in range(n)]
        vel = [base.copy() for _ in range(n)]
    return SpeedField(np.array(vel), np.array(table, dtype=np.intp), kind)


@st.composite
def task_flocks(draw, profile: Profile,
                layouts: Sequence[str] = ("grid", "chain", "ring", "clusters"),
                max_ring: int = 16) -> TaskFlock:
    """A safe flock and k (the check sets D so that every task constraint holds).

    Parameters
    ----------
    profile : Profile
        ``profile.max_boids`` bounds the number of boids (rings may hold up to ``max_ring``).
    layouts : sequence of str
        Layouts of :func:`flock_positions` to draw from.
    max_ring : int
        Largest ring drawn.

    Returns
    -------
    SearchStrategy of verification.cases.TaskFlock

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> from verification import strategies as vs
    >>> from verification.profiles import PROFILES
    >>> @settings(max_examples=5, derandomize=True, database=None, deadline=None)
    ... @given(vs.task_flocks(PROFILES["ci"], layouts=("grid", "chain")))
    ... def check(flock):
    ...     n = flock.positions.shape[0]
    ...     assert 1 <= flock.k < n and flock.layout in ("grid", "chain")
    ...
    >>> check()
    """
    layout = draw(st.sampled_from(list(layouts)))
    hi = max(max_ring, profile.max_boids) if layout == "ring" else max(3, profile.max_boids)
    n = draw(st.integers(3, hi))
    R = draw(st.floats(0.05, 0.5))
    pts, name = draw(flock_positions(n, R, layout))
    k = 2 if layout == "ring" else draw(st.integers(1, n - 1))
    return TaskFlock(pts, k, name)


@st.composite
def consensus_flocks(draw, profile: Profile) -> ConsensusFlock:
    """A safe flock at ``t1 = 0``, all boids with one velocity, every task constraint slack.

    Parameters
    ----------
    profile : Profile
        ``profile.max_boids`` bounds the number of boids.

    Returns
    -------
    SearchStrategy of verification.cases.ConsensusFlock
        Positions, the common velocity, k, R, D (above every boid's distance from its centre and
        at least 2R) and a horizon.

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> from verification import strategies as vs
    >>> from verification.profiles import PROFILES
    >>> from planner.flock.neighbourhoods import knn, neighbourhood_centres
    >>> @settings(max_examples=5, derandomize=True, database=None, deadline=None)
    ... @given(vs.consensus_flocks(PROFILES["ci"]))
    ... def check(flock):
    ...     centres = neighbourhood_centres(flock.positions, knn(flock.positions, flock.k))
    ...     assert np.linalg.norm(flock.positions - centres, axis=1).max() < flock.D
    ...
    >>> check()
    """
    from planner.flock.neighbourhoods import knn, neighbourhood_centres

    fl = draw(flocks(profile, min_boids=2, layout=draw(st.sampled_from(["grid", "chain",
                                                                         "ring"]))))
    n = fl.positions.shape[0]
    k = draw(st.integers(1, n - 1))
    vel = np.array([draw(st.floats(-3, 3)), draw(st.floats(-3, 3))])
    nb = knn(fl.positions, k)
    dev = np.linalg.norm(fl.positions - neighbourhood_centres(fl.positions, nb), axis=1)
    D = float(max(np.max(dev), 2 * fl.R)) * draw(st.floats(1.01, 2.0))
    return ConsensusFlock(fl.positions, vel, k, fl.R, D, draw(st.floats(0.5, 10.0)))


@st.composite
def planning_cases(draw, kinds: Sequence[str] = ("task", "safety", "limits")) -> PlanningCase:
    """One boid's planning problem with every constraint satisfied at ``t0 = 0``.

    The boid and its k neighbours start on a jittered lattice (at least ``2R`` apart); the
    neighbours coast or follow a cubic then coast over the horizon; ``D`` exceeds the
    boid's initial offset from the centre (``g(0) < 0``) and, for k = 1, ``2R``. The boid
    moves relative to its centre with a random velocity. ``safety``: one neighbour is sent
    towards the boid's straight-line path; ``limits``: speed and control limits are added,
    the speed limit above the initial speed; ``entry``: the boid moves outward fast enough
    to cross its circle within the horizon if it coasted. Everything else is drawn freely.

    Parameters
    ----------
    kinds : sequence of {"task", "safety", "limits", "entry"}
        The constructions to draw from.

    Returns
    -------
    SearchStrategy of verification.cases.PlanningCase
        ``params`` holds the keyword arguments of :class:`planner.params.Params`.

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> from verification import strategies as vs
    >>> from verification.profiles import PROFILES
    >>> from planner import STATUSES, Params, plan
    >>> from verification.planning import case_centre
    >>> @settings(max_examples=5, derandomize=True, database=None, deadline=None)
    ... @given(vs.planning_cases(kinds=("task",)))
    ... def check(case):
    ...     result = plan(case.p0, case.v0, t0=case.t0, centre=case_centre(case),
    ...                   params=Params(**case.params), neighbours=case.others)
    ...     assert result.status in STATUSES
    ...     if result.status == "optimal":  # every hard constraint holds, checked exactly
    ...         worst = result.max_constraint
    ...         assert worst.task <= 1e-6 and worst.safety >= -1e-6
    ...
    >>> check()
    """
    kind = draw(st.sampled_from(list(kinds)))
    k = draw(st.integers(1, 3))
    R = draw(st.floats(0.05, 0.2))
    pts, _ = draw(flock_positions(k + 1, R, "grid"))
    p0 = pts[0]
    H = draw(st.floats(1.0, 4.0))
    t_end = H
    neighbours = []
    for j in range(1, k + 1):
        v = np.array([draw(st.floats(-1, 1)), draw(st.floats(-1, 1))])
        if draw(st.booleans()):
            ta = draw(st.floats(0.1, 0.9)) * t_end
            u0 = np.array([draw(st.floats(-1, 1)), draw(st.floats(-1, 1))])
            cub = Cubic(0.0, ta, pts[j], v, u0, np.zeros(2))
            neighbours.append(Trajectory([cub, Coast(ta, t_end, cub.position(ta),
                                                     cub.velocity(ta))]))
        else:
            neighbours.append(Trajectory([Coast(0.0, t_end, pts[j], v)]))
    c0 = np.mean([n.position(0.0) for n in neighbours], axis=0)
    cv = np.mean([n.velocity(0.0) for n in neighbours], axis=0)
    off = float(np.linalg.norm(p0 - c0))
    D = max(off * draw(st.floats(1.05, 2.5)), 2.0 * R * 1.01 if k == 1 else 0.0, 1e-3)
    w = np.array([draw(st.floats(-1.5, 1.5)), draw(st.floats(-1.5, 1.5))])
    if kind == "safety":
        j = draw(st.integers(1, k))
        q = neighbours[j - 1].position(0.0)
        tc = draw(st.floats(0.3, 0.9)) * H
        # boid heads for where neighbour j will be at tc (if j kept coasting)
        target = q + neighbours[j - 1].velocity(0.0) * tc
        v0 = (target - p0) / tc
    elif kind == "entry":
        # leave the circle while coasting, at a time in [0.2 H, 0.6 H]: a junction is due
        s0 = p0 - c0
        n0 = s0 / off if off > 0 else np.array([1.0, 0.0])
        t_hit = draw(st.floats(0.2, 0.6)) * H
        v0 = cv + n0 * (D + off) / t_hit + 0.3 * w
    else:
        v0 = cv + w
    params = dict(R=R, D=D, k=k, horizon=H)
    if kind == "limits":
        params["v_max"] = float(np.linalg.norm(v0)) * draw(st.floats(1.05, 2.0)) + 1e-3
        params["u_max"] = draw(st.floats(0.5, 5.0))
    return PlanningCase(p0, v0, 0.0, tuple(neighbours), tuple(neighbours), params, kind)


@st.composite
def fixed_flock_runs(draw, profile: Profile) -> FlockRun:
    """A small flock with a fixed, connected k-NN topology, every constraint met at t = 0.

    Boids start on a jittered lattice (pairs at least ``2R`` apart), moving with a common
    velocity plus a perturbation of up to 0.5 m/s per axis (boid 0's of length 0.1 to 0.5,
    so the flock is never in consensus at t = 0); ``topology="fixed"`` freezes the
    neighbourhoods at t = 0. ``D`` is the largest initial ``|p_i - c_i|`` times a factor in
    ``[1.05, 2]``, and at least ``2.5 R`` (a small D packs the boids, so safety becomes
    active). k is at least ``ceil(n / 2)``, so the frozen graph is connected (two boids each
    with k >= n/2 neighbours share one).

    Parameters
    ----------
    profile : Profile
        ``profile.sim_boids`` bounds the number of boids, ``profile.sim_duration`` is the
        simulated time.

    Returns
    -------
    SearchStrategy of verification.cases.FlockRun
        ``config`` holds the keyword arguments of :class:`planner.flock.config.FlockConfig`.

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> from verification import strategies as vs
    >>> from verification.profiles import PROFILES
    >>> from planner import FlockConfig
    >>> @settings(max_examples=5, derandomize=True, database=None, deadline=None)
    ... @given(vs.fixed_flock_runs(PROFILES["ci"]))
    ... def check(run):
    ...     config = FlockConfig(**run.config)
    ...     assert config.topology == "fixed" and 2 * config.k >= config.n
    ...
    >>> check()
    """
    from planner.flock.neighbourhoods import knn, neighbourhood_centres

    n = draw(st.integers(3, max(3, profile.sim_boids)))
    k = draw(st.integers((n + 1) // 2, n - 1))
    R = draw(st.floats(0.1, 0.25))
    pts, _ = draw(flock_positions(n, R, "grid"))
    dev = np.linalg.norm(pts - neighbourhood_centres(pts, knn(pts, k)), axis=1)
    D = max(float(np.max(dev)) * draw(st.floats(1.05, 2.0)), 2.5 * R)
    common = np.array([draw(st.floats(-1, 1)), draw(st.floats(-1, 1))])
    pert = np.array(draw(st.lists(st.floats(-0.5, 0.5), min_size=2 * n, max_size=2 * n)))
    pert = pert.reshape(n, 2)
    mag, ang = draw(st.floats(0.1, 0.5)), draw(st.floats(0.0, 2 * np.pi))
    pert[0] = mag * np.array([np.cos(ang), np.sin(ang)])  # never in consensus at t = 0
    vel = common + pert
    cfg = dict(n=n, k=k, R=R, D=D, topology="fixed", duration=profile.sim_duration,
               horizon=2.0, replan_period=0.5, initial=(pts, vel))
    return FlockRun(cfg, "fixed")
