"""Study 06's scorecard: its pre-registered questions, declared once (``CLAIMS``, every test fixed
here before any run) and scored by ``studylib.claims`` from :func:`~.models.collect_metrics`.

No paper makes these claims (the matrix is beyond every paper), so each is marked ``beyond`` and
carries no paper value. Errors are per seed, so each comparison carries the 95 % interval over
seeds. Two learners' seeds are different networks, so their errors are compared unpaired (the
interval of a ratio bounded from the two intervals); the same learner at two sample sizes uses
the same seeds and is compared paired.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from ... import claims as claims_engine
from .models import TITLES

# Fixed with the study, before any run: "offline accuracy predicts closed-loop value" means a
# Spearman rank correlation of at least 0.5 between the offline test NRMSE and the tracking error
# (relative to PD alone) over the (learner, plant) points; fewer than 4 points cannot decide it.
RANK_CORRELATION = 0.5
MIN_POINTS = 4

CLAIMS = claims_engine.declare(
    claims_engine.Every(
        "structure_helps_ood_every_plant",
        "Physical structure helps out of distribution on every plant: on the faster test run, left out "
        "of training, DeLaN's NRMSE is below the MLP's on each plant (ratio DeLaN / MLP − 1 < 0; largest "
        "training size; unpaired seeds)",
        beyond=True, op="<", threshold=0.0),
    claims_engine.Every(
        "structure_helps_in_distribution_every_plant",
        "Physical structure helps in distribution too: on the test run inside the training band, DeLaN's "
        "NRMSE is below the MLP's on each plant (ratio − 1 < 0; largest training size; unpaired seeds)",
        beyond=True, op="<", threshold=0.0),
    claims_engine.Every(
        "more_data_helps_every_learner",
        "More data helps every learner on every plant: the test NRMSE at the largest training size is below "
        "the one at the smallest (ratio − 1 < 0, paired by seed)",
        beyond=True, op="<", threshold=0.0),
    claims_engine.Every(
        "learned_feedforward_beats_pd",
        "Every learned inverse model, used as feedforward to the same PD loop, tracks the test reference "
        "better than PD alone on its plant (tracking RMSE ratio to PD alone − 1 < 0)",
        beyond=True, op="<", threshold=0.0),
    claims_engine.Threshold(
        "offline_predicts_closed_loop",
        "Offline accuracy predicts closed-loop value: over the (learner, plant) points, the Spearman rank "
        f"correlation between the offline test NRMSE and the tracking RMSE relative to PD alone is at "
        f"least {RANK_CORRELATION}",
        beyond=True, op=">=", threshold=RANK_CORRELATION, direction=0.0),
    claims_engine.Every(
        "exact_model_is_the_floor",
        "The plant's exact model is the floor: every learner's test NRMSE is above the exact model's on its "
        "plant (learner − exact > 0)",
        beyond=True, op=">", threshold=0.0),
)


def _q(values) -> claims_engine.Quantity:
    return claims_engine.quantity(values)


def ratio_minus_one(a, b) -> claims_engine.Quantity:
    """``b / a − 1``: per seed when ``paired``-able (same length lists), else bounded unpaired."""
    return claims_engine.difference(a, b, relative=True)


def unpaired_ratio(a, b) -> claims_engine.Quantity:
    """``b / a − 1`` of two learners' per-seed errors, unpaired (their seeds are different nets)."""
    return claims_engine.difference(_q(a), _q(b), relative=True)


def tracking_points(m: dict) -> list[tuple[str, str, float, float]]:
    """(plant, learner, mean test NRMSE, mean tracking RMSE / PD alone) of every learned model."""
    n = str(max(m["sample_sizes"]))
    out = []
    for p in m["plants"]:
        pd = m["tracking"][p]["pd"]
        for lr in m["learners"]:
            out.append((p, lr, float(np.mean(m["nrmse"][p][lr][n]["test"])),
                        float(np.mean(m["tracking"][p][lr])) / pd))
    return out


def spearman(points) -> float:
    """Spearman's rank correlation of the points' (NRMSE, tracking ratio); NaN below MIN_POINTS."""
    if len(points) < MIN_POINTS:
        return math.nan
    x, y = [p[2] for p in points], [p[3] for p in points]
    if np.ptp(x) == 0 or np.ptp(y) == 0:
        return math.nan
    return float(stats.spearmanr(x, y).statistic)


def claims(m: dict) -> list[claims_engine.Verdict]:
    """The scorecard (engine verdicts) from the metrics of :func:`~.models.collect_metrics`."""
    plants, learners, sizes = m["plants"], m["learners"], m["sample_sizes"]
    big, small = str(max(sizes)), str(min(sizes))
    seeds = m["n_seeds"]
    out = []
    both = "delan" in learners and "mlp" in learners
    for cid, part, words in (("structure_helps_ood_every_plant", "ood", "out-of-distribution"),
                             ("structure_helps_in_distribution_every_plant", "test", "in-distribution")):
        vals = ({p: unpaired_ratio(m["nrmse"][p]["mlp"][big][part], m["nrmse"][p]["delan"][big][part])
                 for p in plants} if both else {})
        text = "; ".join(f"{p}: DeLaN {np.mean(m['nrmse'][p]['delan'][big][part]):.3g}, "
                         f"MLP {np.mean(m['nrmse'][p]['mlp'][big][part]):.3g}" for p in plants) if both else ""
        out.append(CLAIMS[cid].evaluate(
            vals, note=(f"Mean {words} NRMSE over {seeds} seeds at {int(big):,} samples, {text}."
                        if both else "This profile does not train both DeLaN and the MLP.")))

    vals = {} if big == small else {
        f"{p}/{lr}": ratio_minus_one(m["nrmse"][p][lr][small]["test"], m["nrmse"][p][lr][big]["test"])
        for p in plants for lr in learners}
    out.append(CLAIMS["more_data_helps_every_learner"].evaluate(
        vals, note=("This profile trains one sample size." if big == small else
                    f"Test NRMSE at {int(small):,} against {int(big):,} training samples, {seeds} seeds each.")))

    vals = {f"{p}/{lr}": (np.asarray(m["tracking"][p][lr]) / m["tracking"][p]["pd"] - 1).tolist()
            for p in plants for lr in learners}
    pd_text = "; ".join(f"{p}: PD alone {m['tracking'][p]['pd'] * 1e3:.3g} mrad, with the exact model "
                        f"{m['tracking'][p]['exact'] * 1e3:.3g}" for p in plants)
    out.append(CLAIMS["learned_feedforward_beats_pd"].evaluate(
        vals, note=f"Tracking RMSE over every actuated joint and step of the test reference; {pd_text}."))

    pts = tracking_points(m)
    rho = spearman(pts)
    out.append(CLAIMS["offline_predicts_closed_loop"].evaluate(
        rho, note=(f"{len(pts)} points (learner, plant), seed means." if len(pts) >= MIN_POINTS else
                   f"Only {len(pts)} points; at least {MIN_POINTS} are needed.")))

    vals = {f"{p}/{lr}": (np.asarray(m["nrmse"][p][lr][big]["test"]) - m["exact"][p]["test"]).tolist()
            for p in plants for lr in learners}
    ex = "; ".join(f"{p} {m['exact'][p]['test']:.3g}" for p in plants)
    out.append(CLAIMS["exact_model_is_the_floor"].evaluate(
        vals, note=f"The exact model's test NRMSE: {ex} (its Coulomb term takes 0 where a joint is at rest or "
                   "reverses inside a step, where the plant's friction holds or switches sign)."))
    return out
