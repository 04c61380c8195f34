"""verification.cases: the regression data files and the trajectories built from them."""

import json
import pathlib

import numpy as np
import pytest

from primitives.arcs import Coast, Cubic
from verification.cases import arcs_trajectory, load_data, pieces_trajectory
from verification.claims._captured import case_example, packed_boid_example

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "verification" / "data"


@pytest.mark.parametrize("path", sorted(DATA.glob("*.json")), ids=lambda p: p.stem)
def test_every_data_file_loads_as_its_json(path):
    assert load_data(path.stem) == json.loads(path.read_text())


@pytest.mark.parametrize("name", ["", "../tests/data/detour_boid", "no_such_case"])
def test_bad_names_name_the_argument(name):
    with pytest.raises(ValueError, match=f"name must be a file name .*got {name!r}"):
        load_data(name)
    with pytest.raises(TypeError, match="name must be a str, got 3"):
        load_data(3)


def test_pieces_are_the_polynomials_they_list():
    c = load_data("packed_boid")
    traj = pieces_trajectory(c["centre"])
    t0, t1, coeffs = c["centre"][0]
    a = np.array(coeffs)
    for t in np.linspace(t0, t1, 7):
        s = t - t0
        expect = sum(a[i] * s**i for i in range(a.shape[0]))
        np.testing.assert_allclose(traj.position(t), expect, rtol=1e-13, atol=1e-13)
    assert traj.t0 == c["centre"][0][0] and traj.t1 == c["centre"][-1][1]


def test_a_coast_record_without_a_state_continues_the_previous_arc():
    cubic = {"kind": "cubic", "t0": 0.0, "t1": 0.5, "p": [1.0, 0.0], "v": [0.0, 1.0],
             "u": [2.0, 0.0], "j": [0.0, -1.0]}
    traj = arcs_trajectory([cubic, {"kind": "coast", "t1": 1.5}])
    first = Cubic(0.0, 0.5, np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([2.0, 0.0]),
                  np.array([0.0, -1.0]))
    np.testing.assert_array_equal(traj.position(0.5), first.position(0.5))
    np.testing.assert_array_equal(traj.velocity(1.5), first.velocity(0.5))
    np.testing.assert_allclose(traj.control(1.0), 0.0, atol=0.0)
    coast = arcs_trajectory([{"kind": "coast", "t0": 0, "t1": 1, "p": [0.0, 0.0],
                              "v": [1.0, 2.0]}])
    np.testing.assert_array_equal(coast.position(1.0), Coast(0, 1, np.zeros(2),
                                                              np.array([1.0, 2.0])).position(1.0))
    with pytest.raises(ValueError, match="arcs must be cubic or coast records"):
        arcs_trajectory([{"kind": "coast", "t1": 1.0}])


def test_pinned_cases_start_where_their_data_say():
    case = case_example("crossing_neighbour")
    raw = load_data("crossing_neighbour")
    np.testing.assert_array_equal(case.p0, raw["p0"])
    assert case.params == raw["params"] and case.neighbours is case.others
    assert case.neighbours[0].t1 == raw["params"]["horizon"]
    packed = packed_boid_example()
    assert packed.t0 == load_data("packed_boid")["t0"] and len(packed.neighbours) == 1
