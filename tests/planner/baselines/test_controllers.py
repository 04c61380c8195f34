"""Tests of the reactive baseline flocking controllers (planner.baselines) as one family: the
package's exports, the shared calling convention, the validation of parameters and input,
and three-dimensional flocks; the helpers the other test modules of the baselines share.

Each module has its own tests: ``test_stepping.py`` (the limits and the zero-order-hold
step), ``test_reynolds.py``, ``test_olfati_saber.py``, ``test_small_qp.py`` and
``test_cbf_qp.py`` (closed forms; scipy's SLSQP / linprog / solve_ivp as independent
methods; invariants on random input). Closed-loop runs through :func:`planner.simulate` are
in ``test_flock.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

import planner.baselines as bl
from planner import ReactiveController
from planner.baselines import CBFQP, OlfatiSaber, Reynolds, min_norm_qp, zoh_step
from planner.neighbourhoods import knn

R = 0.5
FLOATS = {"allow_nan": False, "allow_infinity": False, "allow_subnormal": False}


# ----------------------------------------------------------------------------- helpers
def jittered_grid(rng: np.random.Generator, n: int, spacing: float, jitter: float,
                  d: int = 2) -> np.ndarray:
    """``n`` points on a square grid with uniform jitter: min distance >= spacing - 2 jitter."""
    side = int(np.ceil(n ** (1.0 / d)))
    axes = np.meshgrid(*[np.arange(side)] * d, indexing="ij")
    grid = np.stack(axes, axis=-1).reshape(-1, d)[:n] * spacing
    return grid + rng.uniform(-jitter, jitter, size=(n, d))


def random_flock(seed: int, n: int = 30, spacing: float = 1.8, speed: float = 1.0,
                 spread: float = np.pi, jitter: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    """A seeded 2-D flock without overlaps (jittered grid, jitter relative to the spacing);
    headings uniform in [-spread, spread]."""
    rng = np.random.default_rng(seed)
    p = jittered_grid(rng, n, spacing, jitter * spacing)
    angle = rng.uniform(-spread, spread, n)
    v = speed * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return p, v


# ----------------------------------------------------------------------------- API
def test_all_is_explicit_and_complete():
    assert len(bl.__all__) == len(set(bl.__all__))
    for name in bl.__all__:
        assert hasattr(bl, name), name
    public = {n for n in vars(bl) if not n.startswith("_")} - {"annotations"}
    modules = {"cbf_qp", "olfati_saber", "reynolds", "small_qp", "stepping"}
    assert public - modules - set(bl.__all__) == set()


def test_controllers_share_the_calling_convention():
    p, v = random_flock(3, n=12)
    nb = knn(p, 4)
    for ctl in (Reynolds(R=R, u_max=3.0), OlfatiSaber(R=R, u_max=3.0),
                CBFQP(R=R, D=2.0, u_max=3.0, v_max=2.0)):
        assert isinstance(ctl, ReactiveController)
        u = ctl.control(p, v, nb)
        assert u.shape == p.shape and np.all(np.isfinite(u))
        assert np.all(np.linalg.norm(u, axis=1) <= 3.0 * (1 + 1e-12))
        with pytest.raises(AttributeError):
            ctl.R = 1.0  # frozen


# ----------------------------------------------------------------------------- validation
@pytest.mark.parametrize("factory, field, value", [
    (lambda: Reynolds(R=-1.0), "R", "-1.0"),
    (lambda: Reynolds(R=R, u_max=0.0), "u_max", "0.0"),
    (lambda: Reynolds(R=R, v_max=-2.0), "v_max", "-2.0"),
    (lambda: Reynolds(R=R, w_cohesion=-0.5), "w_cohesion", "-0.5"),
    (lambda: Reynolds(R=R, separation_radius=0.75), "separation_radius", "0.75"),
    (lambda: Reynolds(R=float("nan")), "R", "nan"),
    (lambda: OlfatiSaber(R=R, a=6.0, b=5.0), "a", "6.0"),
    (lambda: OlfatiSaber(R=R, eps=1.5), "eps", "1.5"),
    (lambda: OlfatiSaber(R=R, h=1.0), "h", "1.0"),
    (lambda: OlfatiSaber(R=R, kappa=0.9), "kappa", "0.9"),
    (lambda: OlfatiSaber(R=R, spacing_factor=0.8), "spacing_factor", "0.8"),
    (lambda: OlfatiSaber(R=R, c2=-1.0), "c2", "-1.0"),
    (lambda: CBFQP(R=R, D=0.0), "D", "0.0"),
    (lambda: CBFQP(R=R, D=2.0, safety_gain=-3.0), "safety_gain", "-3.0"),
    (lambda: CBFQP(R=R, D=2.0, margin=-0.1), "margin", "-0.1"),
    (lambda: CBFQP(R=R, D=2.0, polygon_sides=3), "polygon_sides", "3"),
    (lambda: CBFQP(R=R, D=2.0, slack_weight=0.0), "slack_weight", "0.0"),
])
def test_invalid_parameters_name_field_and_value(factory, field, value):
    with pytest.raises(ValueError) as info:
        factory()
    message = str(info.value)
    assert field in message and value in message, message


def test_wrong_types_raise_type_error():
    with pytest.raises(TypeError, match="R"):
        Reynolds(R="big")
    with pytest.raises(TypeError, match="polygon_sides"):
        CBFQP(R=R, D=2.0, polygon_sides=16.5)
    with pytest.raises(TypeError, match="reciprocal"):
        CBFQP(R=R, D=2.0, reciprocal="yes")


@pytest.mark.parametrize("positions, velocities, neighbours, match", [
    (np.zeros(6), np.zeros(6), np.zeros((6, 1), int), r"positions must have shape \(N, d\)"),
    (np.zeros((4, 2)), np.zeros((4, 3)), [[1], [0], [3], [2]], r"velocities must have shape \(4,"),
    (np.zeros((4, 2)), np.zeros((4, 2)), [[1, 2], [0, 2]], r"neighbours must have shape"),
    (np.zeros((4, 2)), np.zeros((4, 2)), [[1], [0], [2], [2]], "its own neighbour"),
    (np.zeros((4, 2)), np.zeros((4, 2)), [[1], [0], [7], [2]], r"indices in \[0, 4\)"),
    (np.zeros((4, 2)), np.zeros((4, 2)), [[1, 1], [0, 2], [0, 1], [0, 1]], "repeat an index"),
    (np.zeros((4, 2)), np.zeros((4, 2)), np.zeros((4, 4), int), "1 <= k < N"),
    (np.full((4, 2), np.nan), np.zeros((4, 2)), [[1], [0], [3], [2]], "positions must be finite"),
])
def test_wrong_shapes_and_contents_raise(positions, velocities, neighbours, match):
    for ctl in (Reynolds(R=R), OlfatiSaber(R=R), CBFQP(R=R, D=2.0)):
        with pytest.raises(ValueError, match=match):
            ctl.control(positions, velocities, neighbours)


def test_float_neighbours_raise_type_error():
    with pytest.raises(TypeError, match="integer"):
        Reynolds(R=R).control(np.eye(3), np.zeros((3, 3)), [[1.0], [0.0], [1.0]])


def test_step_rejects_bad_input():
    p, v = np.zeros((3, 2)), np.zeros((3, 2))
    with pytest.raises(ValueError, match="dt"):
        zoh_step(p, v, v, 0.0)
    with pytest.raises(ValueError, match=r"controls must have shape \(3, 2\)"):
        zoh_step(p, v, np.zeros((3, 3)), 0.1)
    with pytest.raises(ValueError, match=r"\|v_1\|"):
        zoh_step(p, [[0, 0], [3, 0], [0, 0]], v, 0.1, v_max=2.0)
    with pytest.raises(ValueError, match="G must have shape"):
        min_norm_qp(np.zeros((2, 3)), np.zeros((2,)))


def test_three_dimensional_flocks():
    rng = np.random.default_rng(2)
    p = jittered_grid(rng, 27, 1.6, 0.2, d=3)
    v = rng.normal(size=(27, 3))
    nb = knn(p, 6)
    for ctl in (Reynolds(R=R, u_max=2.0), OlfatiSaber(R=R, u_max=2.0),
                CBFQP(R=R, D=2.0, u_max=2.0, v_max=3.0)):
        u = ctl.control(p, v, nb)
        assert u.shape == (27, 3) and np.all(np.isfinite(u))
        assert np.all(np.linalg.norm(u, axis=1) <= 2.0 * (1 + 1e-12))
    C = CBFQP(R=R, D=2.0, u_max=2.0).constraints(p, v, nb)
    assert C.kinds.count("control") == 6                        # the inscribed cube
