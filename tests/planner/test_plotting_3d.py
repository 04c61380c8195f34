"""3-D runs plot: trajectories and animation as the projection onto the x-y plane."""

import numpy as np
import pytest

from planner import FlockConfig, simulate
from planner import plotting as pl

pytest.importorskip("matplotlib", reason="matplotlib is in the plot extra")


@pytest.fixture(scope="module")
def flock3d():
    p = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.3], [0.0, 1.0, -0.3], [1.0, 1.0, 0.6]])
    v = np.array([[0.5, 0.1, 0.0], [0.4, 0.0, 0.1], [0.5, -0.1, 0.0], [0.3, 0.2, -0.1]])
    cfg = FlockConfig(n=4, k=2, duration=0.5, initial=(p, v))
    res = simulate(cfg)
    assert res.positions.shape[2] == 3
    return res


def test_data_twins_project_onto_the_xy_plane(flock3d):
    tr = pl.trajectories_data(flock3d)
    assert tr["projection"] == "x-y"
    np.testing.assert_array_equal(tr["paths"], flock3d.positions[..., :2])
    assert all(seg.shape[1:] == (2, 2) for seg in tr["links"])
    an = pl.animation_data(flock3d)
    assert an["projection"] == "x-y" and an["positions"].shape[2] == 2
    ts = pl.timeseries_data(flock3d)  # 3-D distances, unprojected
    assert ts["distance_ratio"].shape == flock3d.times.shape


def test_plotting_a_3d_result_writes_the_files(flock3d, tmp_path):
    fig = pl.plot_trajectories(flock3d, tmp_path / "t.png")
    assert "projected onto x-y" in fig.axes[0].get_title()
    pl.plot_timeseries(flock3d, tmp_path / "s.png")
    pl.animate(flock3d, tmp_path / "f.gif", max_frames=3)
    for name in ("t.png", "s.png", "f.gif"):
        assert (tmp_path / name).stat().st_size > 0


def test_planar_results_are_not_marked_projected():
    res = simulate(FlockConfig(n=3, k=1, duration=0.25))
    assert pl.trajectories_data(res)["projection"] is None
