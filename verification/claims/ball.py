"""The closing remark: any two boids stay inside a ball of diameter N * D."""

from __future__ import annotations

import numpy as np

from planner.flock.neighbourhoods import knn, largest_component_size, neighbourhood_centres

from ..cases import TaskFlock
from ..claim import COUNTEREXAMPLE, HOLDS, Claim, Outcome, Pinned, failed, passed, undecided
from ..strategies import task_flocks

__all__ = ["CLAIM", "CONNECTED", "CORRECTED", "check", "check_connected", "check_corrected",
           "two_pairs", "ring"]

PAPER = ("By the design of the task constraint (16), any two boids i, j will be contained "
         "within a ball of diameter N * D centered on the flock.")

STATEMENT = (
    "For every safe flock state and k in [1, N-1], with D the smallest radius for which every "
    "task constraint |p_i - c_i| <= D holds (c_i the k-NN centre): every boid lies within "
    "N * D / 2 of the flock's centroid (so any two are within N * D).")

CONNECTED_STATEMENT = STATEMENT + (
    " Restricted to flocks whose symmetrised k-NN graph is connected (the fixed and "
    "connected topology of Theorem 2).")

CORRECTED_STATEMENT = (
    "With every task constraint satisfied: (a) each connected component C of the "
    "symmetrised k-NN graph has diameter at most (|C| - 1) * max_i r_k(i), r_k(i) the "
    "distance from i to its k-th nearest neighbour; (b) for k = 1, r_1(i) = |p_i - c_i| "
    "<= D, so a connected flock has diameter <= (N - 1) * D. For k >= 2 no bound in D "
    "alone holds (a ring of N points with k = 2 has diameter ~ N^2 D / pi^2); the library "
    "reports connectivity and the flock radius as metrics and assumes neither bound.")

_MARGIN = 1e-9


def _measure(flock: TaskFlock):
    p, k = flock.positions, flock.k
    nb = knn(p, k)
    dev = np.linalg.norm(p - neighbourhood_centres(p, nb), axis=1)
    D = float(np.max(dev)) * (1 + _MARGIN) + _MARGIN
    centroid = p.mean(axis=0)
    radius = float(np.max(np.linalg.norm(p - centroid, axis=1)))
    diam = float(np.max(np.linalg.norm(p[:, None] - p[None], axis=2)))
    return nb, D, radius, diam


def check(flock: TaskFlock) -> Outcome:
    nb, D, radius, diam = _measure(flock)
    n = flock.positions.shape[0]
    if radius > n * D / 2:
        return failed(f"N = {n}, k = {flock.k}, D = {D:.4g}: a boid is {radius:.4g} from the "
                      f"centroid > N D / 2 = {n * D / 2:.4g} (diameter {diam:.4g}, "
                      f"{flock.layout})", N=n, k=flock.k, D=D, radius=radius, diameter=diam,
                      connected=bool(largest_component_size(nb) == n))
    return passed()


def check_connected(flock: TaskFlock) -> Outcome:
    nb, *_ = _measure(flock)
    if largest_component_size(nb) != flock.positions.shape[0]:
        return undecided("k-NN graph not connected")
    return check(flock)


def check_corrected(flock: TaskFlock) -> Outcome:
    from scipy.sparse.csgraph import connected_components

    from planner.flock.neighbourhoods import knn_graph

    p = flock.positions
    nb, D, _, _ = _measure(flock)
    rk = np.linalg.norm(p[nb[:, -1]] - p, axis=1)
    _, labels = connected_components(knn_graph(nb), directed=False)
    for lab in np.unique(labels):
        idx = np.nonzero(labels == lab)[0]
        q = p[idx]
        diam = float(np.max(np.linalg.norm(q[:, None] - q[None], axis=2)))
        bound = (len(idx) - 1) * float(np.max(rk))
        if diam > bound * (1 + 1e-12) + 1e-12:
            return failed(f"component of {len(idx)} has diameter {diam:.4g} > {bound:.4g}")
        if flock.k == 1 and diam > (len(idx) - 1) * D * (1 + 1e-12):
            return failed(f"k = 1 component diameter {diam:.4g} > (|C| - 1) D")
    return passed()


def two_pairs() -> TaskFlock:
    """Two pairs 1 apart, the pairs 100 apart; k = 1 (D = 1, N D = 4)."""
    return TaskFlock(np.array([[0.0, 0.0], [1.0, 0.0], [100.0, 0.0], [101.0, 0.0]]), 1,
                     "clusters")


def ring(n: int = 12) -> TaskFlock:
    """``n`` boids evenly on the unit circle, k = 2: connected, D = 1 - cos(2 pi / n)."""
    ang = 2 * np.pi * np.arange(n) / n
    return TaskFlock(np.stack([np.cos(ang), np.sin(ang)], axis=1), 2, "ring")


CLAIM = Claim(name="Remark (ball of diameter N D)", paper=PAPER, statement=STATEMENT,
              check=check, strategy=task_flocks, verdict=COUNTEREXAMPLE,
              pinned=(Pinned("two far pairs, k = 1", two_pairs),),
              note="k-NN graphs need not be connected: separate groups each satisfy their "
                   "task constraints at any distance.")

CONNECTED = Claim(
    name="Remark (ball, connected graph)", paper=PAPER, statement=CONNECTED_STATEMENT,
    check=check_connected,
    strategy=lambda prof: task_flocks(prof, layouts=("ring",)),
    verdict=COUNTEREXAMPLE, pinned=(Pinned("ring of 12, k = 2", ring),),
    note="Even connected: on a ring with k = 2 each boid's centre is the midpoint of its "
         "two neighbours, so D shrinks like 1/N^2 while the diameter stays put; N >= 10 "
         "violates N D.")

CORRECTED = Claim(name="Remark (corrected)", paper=PAPER, statement=CORRECTED_STATEMENT,
                  check=check_corrected, strategy=task_flocks, verdict=HOLDS)
