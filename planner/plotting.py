"""Figures of a flock simulation, each with a pure-data twin.

Every figure function ``plot_x(result, ...)`` draws exactly the arrays that its twin
``x_data(result, ...)`` returns (every figure has a pure-data twin), so what a figure shows can be
tested without looking at pixels. Matplotlib is imported only when a figure is drawn, and
only through its object-oriented API (``matplotlib.figure.Figure`` with an Agg canvas): no
pyplot state, no global backend switch. Without the ``plot`` extra the figure functions
raise an ImportError that says how to install it; the data twins need only numpy.

Figures
-------
* :func:`plot_trajectories` -- paths, boid discs of radius R to scale and neighbourhood
  links at a few instants;
* :func:`plot_timeseries` -- four panels: polarization, smallest distance / 2R, largest
  g_i and cumulative energy over time;
* :func:`animate` -- an animated GIF of the flock (PillowWriter), at most
  :data:`MAX_FRAMES` frames at a small dpi.

3-D flocks
----------
The simulation runs in 2-D and 3-D alike. A 3-D result's trajectories and animation are
drawn as their orthogonal projection onto the x-y plane (a ball of radius R projects onto a
disc of radius R, so the discs stay to scale; two discs that overlap in the projection need
not be a collision), and the titles say so; the time series use the 3-D distances, g_i and
energies unchanged. The data twins return the projected arrays and ``projection`` (``None``
for a 2-D result, ``"x-y"`` for a 3-D one).
"""

from __future__ import annotations

import numbers
import os
import pathlib
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from planner.flock.result import FlockResult
from planner.metrics import (
    cumulative_energy,
    nearest_distance,
    polarization,
    task_constraint,
)

if TYPE_CHECKING:  # matplotlib is imported on use
    from matplotlib.figure import Figure

__all__ = [
    "MAX_FRAMES",
    "GIF_DPI",
    "trajectories_data",
    "plot_trajectories",
    "timeseries_data",
    "plot_timeseries",
    "animation_data",
    "animate",
]

#: Largest number of frames :func:`animate` writes (frames are subsampled evenly).
MAX_FRAMES: int = 120

#: Resolution of the GIF frames.
GIF_DPI: int = 60

_INSTALL_HINT = 'plotting needs matplotlib and pillow: pip install "cdflock[plot]"'


def _matplotlib():
    """Import the object-oriented matplotlib pieces or explain how to get them."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError(_INSTALL_HINT) from exc
    return Figure, FigureCanvasAgg


def _figure(figsize):
    Figure, FigureCanvasAgg = _matplotlib()
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def _check_result(result) -> FlockResult:
    if not isinstance(result, FlockResult):
        raise TypeError(f"result must be a FlockResult, got {type(result).__name__}")
    if result.positions.shape[2] not in (2, 3):
        raise ValueError(f"plots need 2-D or 3-D positions: result positions must have last "
                         f"axis 2 or 3, got shape {result.positions.shape}")
    return result


def _projection(result: FlockResult) -> str | None:
    """``None`` for a planar result, ``"x-y"`` when its 3-D positions are projected."""
    return None if result.positions.shape[2] == 2 else "x-y"


def _planar(arr: np.ndarray) -> np.ndarray:
    """Positions ``(..., d)`` projected onto the x-y plane, ``(..., 2)``."""
    return np.asarray(arr)[..., :2]


def _param(result: FlockResult, name: str, value) -> float:
    if value is None:
        value = result.config.get(name)
    if value is None or isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not value > 0:
        raise ValueError(f"{name} must be a positive number (given or in result.config), got "
                         f"{value!r}")
    return float(value)


def _instants(result: FlockResult, instants, count: int) -> np.ndarray:
    T = result.times.shape[0]
    if instants is None:
        if not isinstance(count, numbers.Integral) or isinstance(count, bool) or count < 1:
            raise ValueError(f"count must be a positive integer, got {count!r}")
        return np.unique(np.linspace(0, T - 1, min(int(count), T)).round().astype(int))
    idx = np.asarray(instants)
    if idx.ndim != 1 or not np.issubdtype(idx.dtype, np.integer) or idx.size == 0 \
            or idx.min() < -T or idx.max() >= T:
        raise ValueError(f"instants must be sample indices in [-{T}, {T}), got {instants!r}")
    return np.unique(idx % T)


# ---------------------------------------------------------------------------------------
# trajectories
# ---------------------------------------------------------------------------------------
def trajectories_data(result: FlockResult, *, instants: ArrayLike | None = None, count: int = 3,
                      R: float | None = None) -> dict:
    """The arrays :func:`plot_trajectories` draws.

    Parameters
    ----------
    result : FlockResult
    instants : array of int, optional
        Sample indices at which discs and links are drawn (default ``count`` evenly spaced
        samples, first and last included).
    count : int
    R : float, optional
        Boid radius (default ``result.config["R"]``).

    Returns
    -------
    dict with
        ``paths`` (T, N, 2) sampled positions; ``instants`` (I,) sample indices;
        ``times`` (I,); ``centres`` (I, N, 2) disc centres; ``radius`` float;
        ``links`` list of I arrays of shape (L_i, 2, 2), the segments from every boid to
        each of its neighbours (each undirected link once); ``projection`` ``None``, or
        ``"x-y"`` when a 3-D result was projected onto the x-y plane (see the module notes).
    """
    res = _check_result(result)
    radius = _param(res, "R", R)
    idx = _instants(res, instants, count)
    links = []
    for s in idx:
        nb = res.neighbours[s]
        i = np.repeat(np.arange(res.n), nb.shape[1])
        j = nb.ravel()
        pairs = np.unique(np.sort(np.stack([i, j], axis=1), axis=1), axis=0)
        pos = _planar(res.positions[s])
        links.append(np.stack([pos[pairs[:, 0]], pos[pairs[:, 1]]], axis=1))
    return {"paths": _planar(res.positions), "instants": idx, "times": res.times[idx],
            "centres": _planar(res.positions[idx]), "radius": radius, "links": links,
            "projection": _projection(res)}


def plot_trajectories(result: FlockResult, path: str | os.PathLike[str] | None = None, *,
                      instants: ArrayLike | None = None, count: int = 3,
                      R: float | None = None, dpi: int = 100) -> Figure:
    """Paths of all boids, discs of radius R to scale and k-NN links at a few instants.

    Parameters
    ----------
    result : FlockResult
    path : str or path-like, optional
        Where to save the figure (format from the suffix, e.g. ``.png``).
    instants, count, R
        As for :func:`trajectories_data`.
    dpi : int

    Returns
    -------
    matplotlib.figure.Figure
    """
    data = trajectories_data(result, instants=instants, count=count, R=R)
    fig = _figure((6.0, 6.0))
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    ax = fig.add_subplot(1, 1, 1)
    paths = data["paths"]
    for i in range(paths.shape[1]):
        ax.plot(paths[:, i, 0], paths[:, i, 1], lw=0.6, color="0.6", zorder=1)
    from matplotlib import colormaps
    from matplotlib.patches import Patch

    colours = colormaps["viridis"](np.linspace(0.0, 0.85, len(data["instants"])))
    handles = []
    for q, (centres, segs) in enumerate(zip(data["centres"], data["links"], strict=True)):
        colour = tuple(colours[q])
        ax.add_collection(LineCollection(segs, colors=[colour], lw=0.5, alpha=0.6, zorder=2))
        discs = [Circle(tuple(c), data["radius"]) for c in centres]
        ax.add_collection(PatchCollection(discs, facecolor=colour, edgecolor="k", lw=0.3,
                                          alpha=0.8, zorder=3))
        handles.append(Patch(facecolor=colour, edgecolor="k", lw=0.3,
                             label=f"t = {data['times'][q]:.3g}"))
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(handles=handles, fontsize=7, loc="best")
    times = ", ".join(f"{t:.3g}" for t in data["times"])
    where = "" if data["projection"] is None else " (3-D flock projected onto x-y)"
    ax.set_title(f"flock paths{where}; discs (radius R) and k-NN links at t = {times}",
                 fontsize=9)
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig


# ---------------------------------------------------------------------------------------
# four time series
# ---------------------------------------------------------------------------------------
def timeseries_data(result: FlockResult, *, R: float | None = None,
                    D: float | None = None) -> dict:
    """The arrays :func:`plot_timeseries` draws.

    Returns
    -------
    dict with
        ``times`` (T,); ``polarization`` (T,); ``distance_ratio`` (T,) sampled smallest
        pairwise distance / 2R; ``window_times`` (T - 1,) and ``window_ratio`` (T - 1,)
        the exact smallest distance / 2R in each sampling interval (from
        ``result.metrics["window_min_distance"]``; ``None`` when not recorded), plotted at
        the interval starts; ``largest_g`` (T,) max_i g_i; ``cumulative_energy`` (T,)
        total energy of the flock spent up to each sample (exact from the motions).
    """
    res = _check_result(result)
    radius = _param(res, "R", R)
    flock_d = _param(res, "D", D)
    t = np.asarray(res.times)
    ratio = np.atleast_1d(nearest_distance(res.positions)) / (2.0 * radius)
    wmin = res.metrics.get("window_min_distance")
    if wmin is not None and len(wmin) == t.shape[0] - 1:
        wtimes, wratio = t[:-1], np.asarray(wmin, dtype=float) / (2.0 * radius)
    else:
        wtimes, wratio = None, None
    g = task_constraint(res.positions, res.neighbours, flock_d)
    energy = cumulative_energy(res.motions(), t).sum(axis=1)
    return {"times": t, "polarization": np.atleast_1d(polarization(res.velocities)),
            "distance_ratio": ratio, "window_times": wtimes, "window_ratio": wratio,
            "largest_g": g.max(axis=1), "cumulative_energy": energy}


def plot_timeseries(result: FlockResult, path: str | os.PathLike[str] | None = None, *,
                    R: float | None = None, D: float | None = None, dpi: int = 100
                    ) -> Figure:
    """Polarization, smallest distance / 2R, largest g_i and cumulative energy (4 panels).

    Returns
    -------
    matplotlib.figure.Figure
    """
    data = timeseries_data(result, R=R, D=D)
    fig = _figure((8.0, 6.0))
    axes = fig.subplots(2, 2, sharex=True)
    t = data["times"]
    ax = axes[0, 0]
    ax.plot(t, data["polarization"])
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel("polarization")
    ax = axes[0, 1]
    ax.plot(t, data["distance_ratio"], label="sampled")
    if data["window_ratio"] is not None:
        ax.step(data["window_times"], data["window_ratio"], where="post", lw=0.8,
                label="exact, per interval")
    ax.axhline(1.0, color="r", lw=0.8, ls="--")
    ax.set_ylabel("min distance / 2R")
    ax.legend(fontsize=7)
    ax = axes[1, 0]
    ax.plot(t, data["largest_g"])
    ax.axhline(0.0, color="r", lw=0.8, ls="--")
    ax.set_ylabel("max_i g_i")
    ax.set_xlabel("t")
    ax = axes[1, 1]
    ax.plot(t, data["cumulative_energy"])
    ax.set_ylabel("cumulative energy")
    ax.set_xlabel("t")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig


# ---------------------------------------------------------------------------------------
# animation
# ---------------------------------------------------------------------------------------
def animation_data(result: FlockResult, *, max_frames: int = MAX_FRAMES,
                   R: float | None = None) -> dict:
    """The arrays :func:`animate` draws.

    Returns
    -------
    dict with
        ``frames`` (F,) sample indices, F <= ``max_frames``, first and last included;
        ``times`` (F,); ``positions`` (F, N, 2); ``radius``; ``limits`` ((x0, x1), (y0, y1))
        a fixed view holding every disc of every frame; ``projection`` as in
        :func:`trajectories_data` (3-D positions are projected onto the x-y plane).
    """
    res = _check_result(result)
    radius = _param(res, "R", R)
    if isinstance(max_frames, bool) or not isinstance(max_frames, numbers.Integral) \
            or max_frames < 1:
        raise ValueError(f"max_frames must be a positive integer, got {max_frames!r}")
    T = res.times.shape[0]
    frames = np.unique(np.linspace(0, T - 1, min(int(max_frames), T)).round().astype(int))
    pos = _planar(res.positions[frames])
    lo = pos.min(axis=(0, 1)) - 2 * radius
    hi = pos.max(axis=(0, 1)) + 2 * radius
    return {"frames": frames, "times": res.times[frames], "positions": pos, "radius": radius,
            "limits": ((float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))),
            "projection": _projection(res)}


def animate(result: FlockResult, path: str | os.PathLike[str], *, max_frames: int = MAX_FRAMES,
            dpi: int = GIF_DPI, fps: int = 12, R: float | None = None) -> pathlib.Path:
    """Write an animated GIF of the flock (discs of radius R to scale).

    Parameters
    ----------
    result : FlockResult
    path : str or path-like
        Output file (``.gif``).
    max_frames, dpi, fps
        Size and speed of the GIF.
    R : float, optional

    Returns
    -------
    pathlib.Path
    """
    data = animation_data(result, max_frames=max_frames, R=R)
    fig = _figure((4.0, 4.0))
    try:
        from matplotlib.animation import FuncAnimation, PillowWriter
        from matplotlib.collections import EllipseCollection
    except ImportError as exc:  # pragma: no cover
        raise ImportError(_INSTALL_HINT) from exc
    ax = fig.add_subplot(1, 1, 1)
    (x0, x1), (y0, y1) = data["limits"]
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    pos = data["positions"]
    n = pos.shape[1]
    size = np.full(n, 2.0 * data["radius"])
    coll = EllipseCollection(size, size, np.zeros(n), units="xy", offsets=pos[0],
                             offset_transform=ax.transData, facecolor="tab:blue",
                             edgecolor="k", linewidth=0.3)
    ax.add_collection(coll)
    title = ax.set_title("", fontsize=8)
    where = "" if data["projection"] is None else " (x-y projection)"

    def draw(q: int):
        coll.set_offsets(pos[q])
        title.set_text(f"t = {data['times'][q]:.2f}" + where)
        return coll, title

    out = pathlib.Path(path)
    anim = FuncAnimation(fig, draw, frames=len(data["frames"]), blit=False)
    anim.save(str(out), writer=PillowWriter(fps=fps), dpi=dpi)
    return out
