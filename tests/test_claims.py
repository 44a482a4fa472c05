"""The claims engine on hand-made numbers: every kind at every level, and the classes of defect
that once let a claim pass (none of them may come out ``holds``)."""

import math

import numpy as np
import pytest
from scipy import stats

from studylib import claims as C


# -- quantities and intervals ---------------------------------------------------------------------
def test_interval_is_the_student_t_interval_of_the_mean():
    x = [1.0, 2.0, 3.0, 4.0]
    q = C.quantity(x)
    half = stats.t.ppf(0.975, 3) * np.std(x, ddof=1) / 2.0  # hand: s = 1.291, t = 3.182
    assert q.mean == 2.5 and q.n == 4
    assert q.lo == pytest.approx(2.5 - half) and q.hi == pytest.approx(2.5 + half)
    assert half == pytest.approx(2.0543, abs=1e-4)


def test_deterministic_and_single_seed_quantities():
    d = C.quantity(0.3)
    assert (d.lo, d.hi, d.n, d.has_interval) == (0.3, 0.3, 0, True)
    one = C.quantity([0.3])
    assert one.n == 1 and not one.has_interval
    assert not C.quantity(None).finite and not C.quantity([1.0, float("nan")]).finite
    with pytest.raises(TypeError):
        C.quantity(True)


def test_paired_difference_uses_per_seed_differences():
    a, b = [1.0, 2.0, 3.0], [1.5, 2.5, 3.5]  # b - a = 0.5 on every seed: zero spread
    d = C.difference(a, b)
    assert d.mean == pytest.approx(0.5) and d.lo == pytest.approx(0.5) and d.hi == pytest.approx(0.5)
    unpaired = C.difference(C.quantity(a), C.quantity(b))  # bounded from the two intervals
    assert unpaired.lo < 0 < unpaired.hi


# -- Threshold ------------------------------------------------------------------------------------
T = C.Threshold("t", "error below 0.1", paper_value=0.05, op="<", threshold=0.1, direction=0.2)


@pytest.mark.parametrize("value, level", [
    (0.05, "holds"),                     # deterministic, below
    ([0.05, 0.06, 0.055], "holds"),      # interval below 0.1
    ([0.02, 0.15, 0.05], "partial"),     # mean 0.073 below, interval crosses 0.1
    ([0.05], "partial"),                 # one seed: no interval to check
    ([0.15], "partial"),                 # one seed, only the direction passes
    (0.15, "partial"),                   # direction (< 0.2) holds, not the size (< 0.1)
    (0.3, "fails"),
    (float("nan"), "untestable"),
    (None, "untestable"),
])
def test_threshold_levels(value, level):
    v = T.evaluate(value)
    assert v.verdict == level and v.holds == (level == "holds")
    row = v.row()
    assert row["holds"] == (level == "holds") and row["verdict"] == level
    assert all(x is None or math.isfinite(x) for x in ([row["ours"]] if not isinstance(row["ours"], list) else row["ours"]))


def test_threshold_rejects_a_direction_stricter_than_the_claim():
    with pytest.raises(ValueError):
        C.Threshold("t", "x", op="<", threshold=0.1, direction=0.05)


def test_beyond_paper_claim_carries_no_paper_value():
    with pytest.raises(ValueError):
        C.Threshold("t", "x", paper_value=1.0, beyond=True)
    row = C.Threshold("t", "x", beyond=True, op=">", threshold=0).evaluate(1.0).row()
    assert row["beyond"] and row["paper_value"] is None


# -- Band -----------------------------------------------------------------------------------------
def test_band_levels():
    b = C.Band("b", "misfit about 10 %", paper_value=0.1, lo=0.1 / 3, hi=0.3)
    assert b.evaluate(0.1).verdict == "holds"
    assert b.evaluate([0.03, 0.05, 0.07]).verdict == "partial"  # mean 0.05 in, interval reaches below 1/30
    assert b.evaluate(0.029).verdict == "fails"
    assert b.evaluate(float("inf")).verdict == "untestable"


def test_a_small_gap_that_is_negative_is_not_small():
    """02 gap_small_against_random once passed at -0.21 against "at most 1"."""
    gap = C.Band("gap", "the command error is a small share of the random error", lo=0.0, hi=1.0)
    assert gap.evaluate(-0.211).verdict == "fails"
    assert gap.evaluate(0.3).verdict == "holds"


# -- Order ----------------------------------------------------------------------------------------
def test_order_levels():
    o = C.Order("o", "MLP ahead of LSTM", names=("MLP", "LSTM"), descending=True)
    assert o.evaluate({"MLP": [0.98, 0.979, 0.981], "LSTM": [0.97, 0.971, 0.969]}).verdict == "holds"
    assert o.evaluate({"MLP": [0.98, 0.96, 0.99], "LSTM": [0.97, 0.975, 0.965]}).verdict == "partial"
    assert o.evaluate({"MLP": 0.96, "LSTM": 0.97}).verdict == "fails"
    assert o.evaluate({"MLP": None, "LSTM": 0.97}).verdict == "untestable"
    with pytest.raises(KeyError):
        o.evaluate({"MLP": 0.9})


def test_order_of_three_needs_every_step():
    o = C.Order("o", "a < b < c", names=("a", "b", "c"))
    assert o.evaluate({"a": 1.0, "b": 2.0, "c": 3.0}).verdict == "holds"
    assert o.evaluate({"a": 1.0, "b": 3.0, "c": 2.0}).verdict == "fails"


def test_order_margin_partial_when_only_the_sign_holds():
    o = C.Order("o", "eq. 10 cuts the deviation 3-fold", names=("after", "before"), margin=2.0, relative=True)
    assert o.evaluate({"after": 1.0, "before": 3.5}).verdict == "holds"   # 3.5x
    assert o.evaluate({"after": 1.0, "before": 1.9}).verdict == "partial"  # direction only
    assert o.evaluate({"after": 1.0, "before": 0.9}).verdict == "fails"


def test_no_slack_lets_the_opposite_pass():
    """A margin that would let 'A below B' pass with A above B is refused at declaration."""
    o = C.Order("o", "A below B", names=("A", "B"))
    assert o.evaluate({"A": 1.05, "B": 1.0}).verdict == "fails"
    with pytest.raises(ValueError):
        C.Order("o", "A below B", names=("A", "B"), margin=-0.1)
    with pytest.raises(ValueError):
        C.Order("o", "A below B", names=("A", "A"))


def test_numbers_from_different_runs_are_not_paired():
    """Unpaired seeded quantities are compared by their intervals, which overlap here."""
    o = C.Order("o", "A below B", names=("A", "B"))
    a, b = [1.0, 1.2, 0.8], [1.1, 1.3, 0.9]
    assert o.evaluate({"A": C.quantity(a), "B": C.quantity(b)}).verdict == "partial"
    assert o.evaluate({"A": a, "B": b}).verdict == "holds"  # paired: b - a = 0.1 on every seed


# -- Every ----------------------------------------------------------------------------------------
def test_a_per_channel_claim_is_tested_channel_by_channel():
    """02 torques_fz_match_better was once tested on the average of the channels."""
    e = C.Every("e", "each torque channel below F_y's error", op="<", threshold=16.4)
    per_channel = {"Fz": 10.8, "Tx": 9.3, "Ty": 19.8, "Tz": 20.7}
    assert np.mean(list(per_channel.values())) < 16.4  # the average would have passed
    v = e.evaluate(per_channel)
    assert v.verdict == "fails" and "Ty" in v.reason and "Tz" in v.reason
    assert e.evaluate({"Fz": 10.8, "Tx": 9.3}).verdict == "holds"
    assert e.evaluate({}).verdict == "untestable"
    assert e.evaluate({"Fz": 10.8, "Tx": float("nan")}).verdict == "untestable"
    assert e.evaluate({"Fz": [10.0, 17.0, 12.0], "Tx": 9.3}).verdict == "partial"


# -- Trend ----------------------------------------------------------------------------------------
def test_trend_increasing_and_decreasing():
    dec = C.Trend("d", "error falls with data", shape="decreasing", tol=0.15)
    assert dec.evaluate({100: 1.0, 1000: 0.5}).verdict == "holds"
    assert dec.evaluate({100: 1.0, 1000: 0.95}).verdict == "partial"  # falls, not by 15 %
    assert dec.evaluate({100: 1.0, 1000: 1.1}).verdict == "fails"
    assert dec.evaluate({100: 1.0}).verdict == "untestable"  # a ci grid of one size
    seeded = dec.evaluate({100: [1.0, 1.1, 0.9], 1000: [0.5, 1.2, 0.4]})
    assert seeded.verdict == "partial" and seeded.interval is not None


def test_saturation_needs_a_rise_first():
    """'Saturates' on a curve that never rose is not saturation."""
    sat = C.Trend("s", "accuracy saturates after 4 layers", shape="levels_off", direction="increasing",
                  knee=4, tol=0.01, relative=False)
    never_rose = {1: 0.971, 2: 0.973, 4: 0.973, 8: 0.970}
    assert sat.evaluate(never_rose).verdict == "fails"
    assert sat.evaluate({1: 0.90, 2: 0.95, 4: 0.97, 8: 0.972}).verdict == "holds"
    assert sat.evaluate({1: 0.90, 2: 0.95, 4: 0.97, 8: 0.99}).verdict == "fails"  # keeps rising
    assert sat.evaluate({4: 0.97, 8: 0.972}).verdict == "untestable"
    with pytest.raises(ValueError):
        C.Trend("s", "x", shape="levels_off")


def test_flat_trend():
    flat = C.Trend("f", "flat", shape="flat", tol=0.15)
    assert flat.evaluate({1: 1.0, 2: 1.05, 3: 0.9}).verdict == "holds"
    assert flat.evaluate({1: 1.0, 2: 1.3}).verdict == "fails"


# -- Choice ---------------------------------------------------------------------------------------
def test_choice_flat_within_the_seed_spread_is_untestable():
    ch = C.Choice("c", "tanh is the best activation", expected="tanh")
    flat = {"tanh": [0.100, 0.110, 0.105], "relu": [0.104, 0.108, 0.101]}
    assert ch.evaluate(flat).verdict == "untestable"
    clear = {"tanh": [0.100, 0.101, 0.102], "relu": [0.200, 0.201, 0.199]}
    assert ch.evaluate(clear).verdict == "holds"
    wrong = {"tanh": [0.200, 0.201, 0.199], "relu": [0.100, 0.101, 0.102]}
    assert ch.evaluate(wrong).verdict == "fails"
    assert ch.evaluate({"tanh": [0.1, 0.2]}).verdict == "untestable"
    assert ch.evaluate({"relu": [0.1, 0.2], "sigmoid": [0.3, 0.4]}).verdict == "untestable"
    one_seed = {"tanh": [0.1], "relu": [0.2]}
    assert ch.evaluate(one_seed).verdict == "untestable"


def test_choice_higher_is_better_and_within():
    ch = C.Choice("c", "MLP most accurate", expected="mlp", better="higher")
    assert ch.evaluate({"mlp": 0.98, "lstm": 0.97}).verdict == "holds"
    near = C.Choice("n", "8x32 within 10 % of the best", expected="8x32", within=0.10)
    assert near.evaluate({"8x32": 0.105, "4x32": 0.100}).verdict == "holds"
    assert near.evaluate({"8x32": 0.125, "4x32": 0.100}).verdict == "fails"
    assert near.evaluate({"8x32": [0.10, 0.12, 0.11], "4x32": [0.10, 0.10, 0.10]}).verdict == "partial"



def test_a_verdict_on_part_of_the_set_keeps_only_a_failure():
    """A claim about a whole set, read on the part a profile runs: beaten on the part, it is beaten
    on the whole (fails stands); winning on the part proves nothing about the rest (untestable)."""
    ch = C.Choice("c", "GAN is the best of five", expected="GAN")
    won = ch.evaluate({"GAN": [0.10, 0.11, 0.10], "Base": [0.20, 0.21, 0.20]})
    lost = ch.evaluate({"GAN": [0.20, 0.21, 0.20], "Base": [0.10, 0.11, 0.10]})
    assert (won.verdict, lost.verdict) == ("holds", "fails")
    assert ch.on_part(won, "DualGAN").verdict == "untestable" and not ch.on_part(won, "DualGAN").holds
    assert ch.on_part(won, "DualGAN").interval is None and "DualGAN" in ch.on_part(won, "DualGAN").reason
    part = ch.on_part(lost, "DualGAN")
    assert part.verdict == "fails" and part.interval == lost.interval and part.ours == lost.ours
    every = C.Every("e", "every method below 1", op="<", threshold=1.0)
    assert every.on_part(every.evaluate({"a": [0.5, 0.6, 0.5], "b": [0.5, 0.55, 0.6]}), "c").verdict == "untestable"
    assert every.on_part(every.evaluate({"a": [0.5, 0.6, 0.5], "b": [2.0, 2.1, 2.2]}), "c").verdict == "fails"
    with pytest.raises(ValueError, match="verdict of"):
        every.on_part(won, "c")

# -- scorecards -----------------------------------------------------------------------------------
def test_headline_counts_the_papers_claims_apart_from_the_rest():
    rows = [T.evaluate(0.05).row(), T.evaluate(0.3).row(),
            C.Threshold("x", "beyond", beyond=True, op=">", threshold=0).evaluate(1.0).row()]
    assert C.headline(rows) == ("1 of 2 of the paper's claims reproduced (0 partial, 1 fail, 0 untestable); "
                                "beyond the paper, 1 of 1 hold")


def test_check_declared_refuses_undeclared_or_repeated_verdicts():
    other = C.Threshold("t", "a look-alike", op="<", threshold=0.1)
    C.check_declared([T], [T.evaluate(0.05)])
    with pytest.raises(ValueError):
        C.check_declared([T], [other.evaluate(0.05)])
    with pytest.raises(ValueError):
        C.check_declared([T], [T.evaluate(0.05), T.evaluate(0.06)])
    with pytest.raises(ValueError):
        C.check_declared([T, other], [])


# -- every study declares its claims through the engine -----------------------------------------
def _study_sources(study):
    import importlib
    from pathlib import Path

    module = importlib.import_module(study.params.__module__)
    path = Path(module.__file__)
    files = sorted(path.parent.glob("*.py")) if path.name == "__init__.py" else [path]
    return {f.name: f.read_text() for f in files}


@pytest.mark.parametrize("name", sorted(__import__("studylib.studies", fromlist=["all_studies"]).all_studies()))
def test_every_registered_claim_is_declared_through_the_engine(name):
    import re

    from studylib import studies

    study = studies.get(name)
    assert study.claims, f"{name} declares no claims (Study.claims)"
    assert all(isinstance(c, C.Claim) for c in study.claims), [c for c in study.claims if not isinstance(c, C.Claim)]
    ids = [c.id for c in study.claims]
    assert len(ids) == len(set(ids))
    for c in study.claims:
        assert type(c) is not C.Claim, f"{c.id}: a bare Claim has no test"
    for fname, text in _study_sources(study).items():
        hand = re.findall(r"\bholds\s*=(?!=)", text)
        assert not hand, f"{name}/{fname}: a hand-computed 'holds =' ({len(hand)}); declare the claim instead"


def test_declared_claims_are_a_tuple_looked_up_by_id_with_unique_ids():
    a = C.Threshold("a", "a below 1", paper_value=1.0, op="<", threshold=1.0)
    b = C.Band("b", "b near 1", paper_value=1.0, lo=0.5, hi=2.0)
    both = C.declare(a, b)
    assert both == (a, b) and both["b"] is b and both[0] is a and list(both) == [a, b]
    with pytest.raises(KeyError, match="declared: a, b"):
        both["c"]
    with pytest.raises(ValueError, match="declared twice: a"):
        C.declare(a, b, a)
    with pytest.raises(TypeError):
        C.declare(a, "b")
