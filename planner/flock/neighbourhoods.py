"""k-nearest-neighbour neighbourhoods of a flock and the graphs built on them.

The neighbourhood N_i of boid i is the set of its k nearest other boids (distance agnostic,
as in the paper). This module answers the questions the flock loop and the metrics ask
about those sets:

* :func:`knn` -- the neighbours of every boid, found with a KD-tree in O(N log N), the boid
  itself excluded, ties at equal distance broken by the smaller index;
* :func:`neighbourhood_centres` -- c_i = (1/k) sum_{j in N_i} p_j;
* :func:`neighbourhood_switches` -- which boids changed neighbourhood between two rounds
  and who entered and left;
* :func:`knn_graph`, :func:`greedy_colouring`, :func:`colour_classes` -- a greedy colouring
  of the symmetrised k-NN graph: boids of one colour are not each other's neighbours, so a
  colour class can be planned in one batch while the classes go one after another;
* :func:`largest_component_size` -- the size of the largest connected component of the
  undirected k-NN graph.

Nothing here assumes the space has two dimensions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from primitives.validation import integer_at_least, neighbour_indices, points

__all__ = [
    "TIE_RTOL",
    "knn",
    "neighbourhood_centres",
    "NeighbourhoodSwitches",
    "neighbourhood_switches",
    "knn_graph",
    "greedy_colouring",
    "colour_classes",
    "largest_component_size",
]

#: Two squared distances within this relative tolerance may be a tie the KD-tree ordered
#: arbitrarily; such rows are re-resolved exactly (by squared distance, then index).
TIE_RTOL: float = 1e-12


def _order_row(i: int, cand: np.ndarray, pts: np.ndarray, k: int) -> tuple[np.ndarray, float]:
    """The k nearest of ``cand`` (self removed) by exact squared distance, then index."""
    cand = cand[cand != i]
    d2 = np.sum((pts[cand] - pts[i]) ** 2, axis=1)
    order = np.lexsort((cand, d2))
    return cand[order[:k]], float(d2[order[k - 1]])


def knn(positions: ArrayLike, k: int) -> np.ndarray:
    """Indices of the k nearest other boids of every boid.

    Parameters
    ----------
    positions : array, shape (N, d)
        Positions of the N boids (N >= 2).
    k : int
        Neighbourhood size, 1 <= k <= N - 1.

    Returns
    -------
    array of int, shape (N, k)
        Row i lists the neighbours of boid i from nearest to farthest. The boid itself is
        never listed (also when another boid sits on the same point). Boids at the same
        squared distance are ordered by index, so the result is a deterministic function of
        ``positions``; a KD-tree (``scipy.spatial.cKDTree``) keeps the cost O(N log N).
    """
    pts = points("positions", positions, min_points=2)
    n = pts.shape[0]
    k = integer_at_least("k", k, 1, high=n - 1)
    m = min(n, k + 2)
    tree = cKDTree(pts)
    _, idx = tree.query(pts, k=m)
    idx = np.asarray(idx, dtype=np.intp).reshape(n, m)
    out = np.empty((n, k), dtype=np.intp)
    rows = np.arange(n)
    # Exact squared distances for the candidates, then (distance, index) order with self out.
    d2 = np.sum((pts[idx] - pts[:, None, :]) ** 2, axis=2)
    d2 = np.where(idx == rows[:, None], -1.0, d2)  # self first, then dropped
    order = np.lexsort((idx, d2), axis=1)
    idx_sorted = np.take_along_axis(idx, order, axis=1)
    d2_sorted = np.take_along_axis(d2, order, axis=1)
    self_first = idx_sorted[:, 0] == rows
    out[self_first] = idx_sorted[self_first, 1:k + 1]
    kth = np.where(self_first, d2_sorted[:, min(k, m - 1)], np.inf)
    if m < n:
        # A candidate the tree did not return may tie with the k-th one when the farthest
        # returned candidate is (numerically) at the k-th distance: resolve those rows exactly.
        far = d2_sorted[:, -1]
        suspect = ~self_first | (far <= kth * (1.0 + 4 * TIE_RTOL) + 0.0)
    else:
        suspect = ~self_first
    for i in np.nonzero(suspect)[0]:
        if m < n and self_first[i]:
            radius = np.sqrt(kth[i]) * (1.0 + 4 * TIE_RTOL) + np.finfo(float).tiny
            cand = np.asarray(tree.query_ball_point(pts[i], radius), dtype=np.intp)
            if cand.size < k + 1:
                cand = np.arange(n)
        else:
            cand = idx[i] if m == n else np.arange(n)
        out[i], _ = _order_row(int(i), cand, pts, k)
    return out


def neighbourhood_centres(positions: ArrayLike, neighbours: ArrayLike) -> np.ndarray:
    """Neighbourhood centres c_i = (1/k) sum_{j in N_i} p_j.

    Parameters
    ----------
    positions : array, shape (N, d) or (T, N, d)
    neighbours : array of int, shape (N, k) or (T, N, k)
        Matching the leading axes of ``positions``.

    Returns
    -------
    array, shape of ``positions``
    """
    pts = points("positions", positions, series=True)
    nb = neighbour_indices("neighbours", neighbours, leading=pts.shape[:-1])
    if pts.ndim == 2:
        return pts[nb].mean(axis=1)
    t = np.arange(pts.shape[0])[:, None, None]
    return pts[t, nb].mean(axis=2)


@dataclass(frozen=True, slots=True)
class NeighbourhoodSwitches:
    """Neighbourhood changes between two rounds.

    Attributes
    ----------
    boids : array of int, shape (S,)
        The boids whose neighbour *set* changed (order within a row does not matter), sorted.
    entering : tuple of S int arrays
        ``entering[s]`` are the boids that joined N_{boids[s]}, sorted.
    leaving : tuple of S int arrays
        ``leaving[s]`` are the boids that left N_{boids[s]}, sorted.
    changed : array of bool, shape (N,)
        ``changed[i]`` tells whether boid i switched.
    """

    boids: np.ndarray
    entering: tuple[np.ndarray, ...]
    leaving: tuple[np.ndarray, ...]
    changed: np.ndarray

    def __len__(self) -> int:
        return int(self.boids.shape[0])

    def __iter__(self):
        """Yield ``(boid, entering, leaving)`` for every switching boid."""
        for s in range(len(self)):
            yield int(self.boids[s]), self.entering[s], self.leaving[s]


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr)
    arr.flags.writeable = False
    return arr


def neighbourhood_switches(old: ArrayLike, new: ArrayLike) -> NeighbourhoodSwitches:
    """Which boids changed neighbourhood between two rounds, and how.

    Parameters
    ----------
    old, new : array of int, shape (N, k)
        Neighbour indices of the previous and the current round (as from :func:`knn`).

    Returns
    -------
    NeighbourhoodSwitches
    """
    a = neighbour_indices("old", old)
    b = neighbour_indices("new", new)
    if a.shape != b.shape:
        raise ValueError(f"old and new must have the same shape, got {a.shape} and {b.shape}")
    changed = np.any(np.sort(a, axis=1) != np.sort(b, axis=1), axis=1)
    boids = np.nonzero(changed)[0].astype(np.intp)
    entering = tuple(_readonly(np.setdiff1d(b[i], a[i]).astype(np.intp)) for i in boids)
    leaving = tuple(_readonly(np.setdiff1d(a[i], b[i]).astype(np.intp)) for i in boids)
    return NeighbourhoodSwitches(_readonly(boids), entering, leaving, _readonly(changed))


def knn_graph(neighbours: ArrayLike, *, symmetric: bool = True) -> csr_matrix:
    """Adjacency matrix of the k-NN graph.

    Parameters
    ----------
    neighbours : array of int, shape (N, k)
    symmetric : bool
        If true (default) an edge i--j exists when j is in N_i *or* i is in N_j.

    Returns
    -------
    scipy.sparse.csr_matrix of bool, shape (N, N)
        Entry (i, j) is true when j in N_i (or, symmetrised, either way round).
    """
    nb = neighbour_indices("neighbours", neighbours)
    n, k = nb.shape
    rows = np.repeat(np.arange(n), k)
    cols = nb.ravel()
    if symmetric:
        rows, cols = np.concatenate((rows, cols)), np.concatenate((cols, rows))
    data = np.ones(rows.shape[0], dtype=bool)
    graph = coo_matrix((data, (rows, cols)), shape=(n, n)).tocsr()
    graph.sum_duplicates()
    return graph


def greedy_colouring(neighbours: ArrayLike, order: ArrayLike | None = None) -> np.ndarray:
    """Greedy colouring of the symmetrised k-NN graph.

    Boids are visited in priority ``order``; each gets the smallest colour that none of its
    (symmetrised) neighbours already has. Two boids of one colour are therefore never in
    each other's neighbourhood, so they can plan in one batch against the same predictions.
    The number of colours is at most the largest degree plus one (in the plane the degree of
    a k-NN graph is bounded by a constant times k), and the cost is O(N k).

    Parameters
    ----------
    neighbours : array of int, shape (N, k)
    order : array of int, shape (N,), optional
        A permutation of ``range(N)``: the priority order (default: by index).

    Returns
    -------
    array of int, shape (N,)
        Colour of every boid, 0, 1, ...; colour 0 holds the first boid of ``order``.
    """
    graph = knn_graph(neighbours, symmetric=True)
    n = graph.shape[0]
    if order is None:
        seq = np.arange(n)
    else:
        seq = np.asarray(order)
        if seq.shape != (n,) or not np.issubdtype(seq.dtype, np.integer) or not np.array_equal(
            np.sort(seq), np.arange(n)
        ):
            raise ValueError(f"order must be a permutation of range({n}), got {seq!r}")
    colours = np.full(n, -1, dtype=np.intp)
    indptr, indices = graph.indptr, graph.indices
    for i in seq:
        taken = colours[indices[indptr[i]:indptr[i + 1]]]
        taken = taken[taken >= 0]
        if taken.size == 0:
            colours[i] = 0
            continue
        used = np.zeros(taken.size + 1, dtype=bool)
        used[taken[taken <= taken.size]] = True
        colours[i] = int(np.argmin(used))
    return colours


def colour_classes(colours: ArrayLike) -> list[np.ndarray]:
    """Boids of every colour, colour 0 first (the sequential planning order).

    Parameters
    ----------
    colours : array of int, shape (N,)
        As from :func:`greedy_colouring`.

    Returns
    -------
    list of int arrays
        ``classes[c]`` are the boids of colour c, sorted by index.
    """
    col = np.asarray(colours)
    if col.ndim != 1 or (col.size and not np.issubdtype(col.dtype, np.integer)):
        raise ValueError(f"colours must be a 1-D integer array, got {col!r}")
    if col.size and col.min() < 0:
        raise ValueError(f"colours must be >= 0, got minimum {col.min()}")
    if col.size == 0:
        return []
    return [np.nonzero(col == c)[0] for c in range(int(col.max()) + 1) if np.any(col == c)]


def largest_component_size(neighbours: ArrayLike) -> int | np.ndarray:
    """Size of the largest connected component of the undirected k-NN graph.

    Parameters
    ----------
    neighbours : array of int, shape (N, k) or (T, N, k)

    Returns
    -------
    int, or array of int of shape (T,) for a stack of rounds
    """
    nb = np.asarray(neighbours)
    if nb.ndim == 3:
        return np.array([largest_component_size(row) for row in nb], dtype=np.intp)
    graph = knn_graph(nb, symmetric=True)
    _, labels = connected_components(graph, directed=False)
    return int(np.bincount(labels).max())
