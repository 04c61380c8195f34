"""Every claim under the ``ci`` profile: its verdict must be the recorded one.

A claim whose run crashes, or whose verdict differs from the verdict recorded in its
:class:`~verification.claim.Claim`, fails here. Counterexample pins are also checked on
their own: the original check must fail on them and the corrected statement must hold.
"""

import pytest
from hypothesis import example, given, settings

from verification.claim import COUNTEREXAMPLE, FAIL, PASS
from verification.claims import ALL_CLAIMS, ball, lemma2, lemma3, property1
from verification.profiles import PROFILES
from verification.runner import run_claim
from verification.strategies import (
    boundary_scenes,
    coast_scenes,
    random_motion_scenes,
    switch_scenes,
    task_flocks,
)

CI = PROFILES["ci"]


@pytest.mark.parametrize("claim", ALL_CLAIMS, ids=lambda c: c.name)
def test_claim_verdict_is_the_recorded_one(claim):
    res = run_claim(claim, "ci")
    assert res.error is None, res.error
    assert res.verdict == claim.verdict, (res.verdict, res.counterexample)
    assert res.examples > 0
    if res.verdict == COUNTEREXAMPLE:
        assert res.counterexample["detail"]


@pytest.mark.parametrize("claim", [c for c in ALL_CLAIMS if c.pinned], ids=lambda c: c.name)
def test_pinned_examples_keep_their_outcome(claim):
    # a counterexample pin must still fail; a regression pin of a claim that holds must pass
    want = FAIL if claim.verdict == COUNTEREXAMPLE else PASS
    for pin in claim.pinned:
        assert claim.check(pin.build()).status == want, pin.label


@settings(max_examples=10)
@given(switch_scenes())
@example(lemma2.half_symmetric_example())
def test_lemma2_corrected_step_on_pins(scene):
    assert lemma2.check_corrected(scene).status == PASS


@settings(max_examples=10)
@given(boundary_scenes())
@example(property1.chord_example())
def test_property1_corrected_on_pins(scene):
    assert property1.check_corrected(scene).status == PASS


@settings(max_examples=10)
@given(coast_scenes())
@example(lemma3.matched_example())
def test_lemma3_corrected_on_pins(scene):
    assert lemma3.check_corrected(scene).status == PASS


@settings(max_examples=10)
@given(task_flocks(CI))
@example(ball.two_pairs())
@example(ball.ring(12))
def test_ball_corrected_on_pins(flock):
    assert ball.check_corrected(flock).status == PASS


def test_ring_bound_is_quadratic():
    # The ring's diameter over D grows like N^2 / pi^2: the reason no N D bound holds.
    import numpy as np

    ratios = []
    for n in (10, 20, 40):
        f = ball.ring(n)
        _, D, _, diam = ball._measure(f)
        ratios.append(diam / D / n**2)
    assert np.allclose(ratios, 1 / np.pi**2, rtol=0.05)


@settings(max_examples=5)
@given(random_motion_scenes(CI))
def test_lemma1_and_lemma2_agree_on_random_motion(scene):
    from verification.claims import lemma1

    assert lemma1.check(scene).status == PASS
    assert lemma2.check(scene).status == PASS
