"""Tests for planner.plotting: the data twins, written files, the missing-extra message."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from planner import plotting as P
from planner.metrics import compute_metrics
from planner.neighbourhoods import knn
from planner.result import FlockResult, pack_motions

PNG = b"\x89PNG\r\n\x1a\n"


def straight_flock(T: int = 30, n: int = 5, R: float = 0.2, D: float = 1.5) -> FlockResult:
    """n boids in a row moving with velocity (1, 0.5) over t in [0, 3]."""
    p0 = np.stack([np.arange(n) * 1.0, np.zeros(n)], axis=1)
    v0 = np.tile([1.0, 0.5], (n, 1))
    t = np.linspace(0.0, 3.0, T)
    pos = p0[None] + t[:, None, None] * v0[None]
    vel = np.broadcast_to(v0, pos.shape)
    nb = np.stack([knn(pos[s], 2) for s in range(T)])
    motions = []
    for i in range(n):
        c = np.zeros((1, 4, 2))
        c[0, 0], c[0, 1] = p0[i], v0[i]
        c[0, 2] = [0.1 * i, 0.0]  # u = (0.2 i, 0): energy 1/2 (0.2 i)^2 * 3
        motions.append((np.array([0.0, 3.0]), c))
    # the c2 term bends the paths: recompute states from the motions for consistency
    for i, (_, c) in enumerate(motions):
        pos[:, i] = c[0, 0] + c[0, 1] * t[:, None] + c[0, 2] * t[:, None] ** 2
    vel = np.array(vel)
    for i, (_, c) in enumerate(motions):
        vel[:, i] = c[0, 1] + 2 * c[0, 2] * t[:, None]
    b, c, off = pack_motions(motions)
    metrics = compute_metrics(t, pos, vel, nb, R=R, D=D, motions=motions)
    return FlockResult(t, pos, vel, np.zeros(n), nb, b, c, off, metrics=metrics,
                       config={"R": R, "D": D, "n": n, "k": 2})


@pytest.fixture(scope="module")
def result():
    return straight_flock()


def test_all_is_exported():
    for name in P.__all__:
        assert hasattr(P, name)


def test_trajectories_data(result):
    d = P.trajectories_data(result, count=3)
    np.testing.assert_array_equal(d["instants"], [0, 14, 29])
    assert d["radius"] == 0.2
    np.testing.assert_array_equal(d["centres"][0], result.positions[0])
    # boids in a row with k = 2: links are the segments of the row (i, i+1) and (i, i+2)
    segs = d["links"][0]
    lengths = np.sort(np.linalg.norm(segs[:, 0] - segs[:, 1], axis=1))
    assert len(segs) == len({tuple(sorted(x)) for x in
                             zip(np.repeat(range(5), 2), result.neighbours[0].ravel(),
                                 strict=True)})
    assert lengths.min() == pytest.approx(1.0)
    d2 = P.trajectories_data(result, instants=[-1])
    np.testing.assert_array_equal(d2["instants"], [29])
    with pytest.raises(ValueError, match="instants"):
        P.trajectories_data(result, instants=[99])
    with pytest.raises(TypeError, match="result"):
        P.trajectories_data("nope")


def test_timeseries_data(result):
    d = P.timeseries_data(result)
    t = d["times"]
    assert d["polarization"].shape == t.shape
    # distances between the row's boids grow, smallest at t = 0 (1 m apart)
    assert d["distance_ratio"][0] == pytest.approx(1.0 / 0.4)
    assert d["window_ratio"].shape == (t.shape[0] - 1,)
    assert np.all(d["window_ratio"] <= d["distance_ratio"][:-1] + 1e-12)
    # cumulative energy: sum_i 1/2 (0.2 i)^2 t
    expect = 0.5 * sum((0.2 * i) ** 2 for i in range(5)) * t
    np.testing.assert_allclose(d["cumulative_energy"], expect, atol=1e-12)
    assert d["largest_g"].shape == t.shape
    with pytest.raises(ValueError, match="D must be"):
        P.timeseries_data(result, D=-1.0)


def test_animation_data(result):
    d = P.animation_data(result, max_frames=7)
    assert len(d["frames"]) == 7 and d["frames"][0] == 0 and d["frames"][-1] == 29
    (x0, x1), (y0, y1) = d["limits"]
    assert x0 <= d["positions"][..., 0].min() - 0.2 and x1 >= d["positions"][..., 0].max() + 0.2
    assert P.animation_data(result)["frames"].shape[0] == 30
    with pytest.raises(ValueError, match="max_frames"):
        P.animation_data(result, max_frames=0)


def test_figures_written(result, tmp_path):
    f1 = tmp_path / "traj.png"
    f2 = tmp_path / "series.png"
    fig = P.plot_trajectories(result, f1, dpi=40)
    P.plot_timeseries(result, f2, dpi=40)
    assert f1.read_bytes()[:8] == PNG and f2.read_bytes()[:8] == PNG
    # one link collection and one disc collection (a path per boid) per instant
    coll = fig.axes[0].collections
    assert len(coll) == 2 * 3
    assert [len(c.get_paths()) for c in coll[1::2]] == [5, 5, 5]


def test_gif_written(tmp_path):
    res = straight_flock(T=12)
    out = P.animate(res, tmp_path / "flock.gif", max_frames=6, dpi=30)
    head = out.read_bytes()[:6]
    assert head in (b"GIF89a", b"GIF87a")


def test_clear_message_without_matplotlib(result, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(ImportError, match=r'pip install "cdflock\[plot\]"'):
        P.plot_trajectories(result)
    # the data twins still work
    assert P.trajectories_data(result)["radius"] == 0.2
