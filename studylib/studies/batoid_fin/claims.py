"""Study 02's claims: the paper's numbers, each claim's test and threshold declared before any run
(:data:`CLAIMS`, with the paper's words they rest on), and :func:`claims`, which evaluates them on
the notebook's results through :mod:`studylib.claims` (a claim resting on a training that ran into
its epoch cap comes out untestable)."""

from __future__ import annotations

import numpy as np

from ... import claims as claims_engine
from ...plants.fin import CHANNELS
from .evaluation import GROUPS

PAPER = {"mlp_acc": 0.968, "lstm_acc": 0.957, "filter_gain": 0.15, "mean_before": 6.54, "mean_after": 1.04,
         "last_before": 12.63, "saturation_layers": 5}
# The claims' tests, fixed in this module before any run, each from the paper's words (section quoted).
ACC_FLOOR = 0.95     # §V.A reports 96.8 % (MLP) and 95.7 % (LSTM): both networks above 95 %
TOL_PP = 0.01        # depth claims (§V.A-B, Fig. 4): a change under one accuracy point is "not significant";
#                      the paper reports its MLP-LSTM gap of 1.1 points as a difference worth stating
KNEE = 4             # §V.A "more than three" hidden layers are stable; §V.B "saturates after 5 layers",
#                      counting the output as the paper does for its 4-hidden-layer 174-100-100-100-100-1 net
FILTER_GAIN = 0.075  # §IV.A "improves model accuracy by about 15%": at least half of those 15 points
CUT_FACTOR = 3.0     # §V.D "significantly improved", 6.54° → 1.04° (6.3-fold) in Fig. 6: at least 3-fold
SHARE_MAX = 0.5      # §V.E "a relatively small proportion of the total error": less than half of it

# the claims that read the compared LSTM, and why they are untestable where a profile trains none
LSTM_CLAIMS = ("lstm_accuracy", "mlp_ahead_of_lstm", "mlp_converges_faster", "mlp_trains_faster")
NO_LSTM = ("train_lstm is off: to early stopping one LSTM seed costs several hundred seconds here, its three "
           "seeds about twice this study's default time; the paper profile trains it, figures/paper/02_batoid_fin")

CLAIMS = claims_engine.declare(
    claims_engine.Threshold(
        "mlp_accuracy", "The MLP's test accuracy (eq. 9) is above 95 %", paper_value=PAPER["mlp_acc"],
        op=">", threshold=ACC_FLOOR),
    claims_engine.Threshold(
        "lstm_accuracy", "The LSTM's test accuracy (eq. 9) is above 95 %", paper_value=PAPER["lstm_acc"],
        op=">", threshold=ACC_FLOOR),
    claims_engine.Order(
        "mlp_ahead_of_lstm", "The MLP is more accurate than the LSTM on the test set (eq. 9)",
        paper_value=[PAPER["mlp_acc"], PAPER["lstm_acc"]], names=("MLP", "LSTM"), descending=True),
    claims_engine.Order(
        "mlp_converges_faster", "The MLP converges faster than the LSTM: fewer epochs until early stopping "
        "(patience 30) ends its training", paper_value="faster convergence (§V.A)", names=("MLP", "LSTM")),
    claims_engine.Order(
        "mlp_trains_faster", "The MLP's training takes less time than the LSTM's: its epochs to the stopping "
        "rule times the cost of one epoch, measured in turns in one process",
        paper_value="shorter training time (§V.A, Fig. 4a)", names=("MLP", "LSTM")),
    claims_engine.Trend(
        "mlp_saturates", f"MLP validation accuracy rises (more than a point) up to {KNEE} hidden layers, then "
        "stays within a point of it (saturates)", paper_value="saturates after 5 layers (§V.B)",
        shape="levels_off", direction="increasing", knee=KNEE, tol=TOL_PP, relative=False),
    claims_engine.Every(
        "shallow_mlp_fits_poorly", f"MLPs of one and of two hidden layers fit poorly: each one's validation "
        f"accuracy is more than a point below the {KNEE}-layer MLP's", paper_value="1-2 layers fit poorly (§V.A)",
        op=">", threshold=TOL_PP, direction=0.0),
    claims_engine.Trend(
        "lstm_declines_with_depth", "LSTM validation accuracy falls with depth: more than a point lower at the "
        "deepest sweep point than at the shallowest", paper_value="decreases rapidly (§V.A)",
        shape="decreasing", tol=TOL_PP, relative=False),
    claims_engine.Order(
        "filter_improves_accuracy", "The 30 Hz low-pass improves the MLP's test accuracy by about 15 % "
        f"(by at least {100 * FILTER_GAIN:g} points)", paper_value=PAPER["filter_gain"],
        names=("filtered", "unfiltered"), descending=True, margin=FILTER_GAIN),
    claims_engine.Order(
        "eq10_cuts_deviation", f"Eq. 10 cuts the mean angle deviation at least {CUT_FACTOR:.0f}-fold",
        paper_value=[PAPER["mean_after"], PAPER["mean_before"]], names=("after", "before"),
        margin=CUT_FACTOR - 1, relative=True),
    claims_engine.Order(
        "vg1_above_vg2", "Validation Group 1's DTW error (eq. 12) is above Group 2's (Fig. 8)",
        paper_value="VG1 > VG2 (Fig. 8)", names=("VG1", "VG2"), descending=True),
    claims_engine.Band(
        "gap_small_against_random", "The command error, VG1 − VG2, is a small share (under half) of the total "
        "error VG1", paper_value="a relatively small proportion (§V.E)", lo=0.0, hi=SHARE_MAX),
    claims_engine.Every(
        "torques_fz_match_better", "In both validation groups each of F_z, T_x, T_y and T_z matches its target "
        "better than F_x and F_y do (eq. 12 per channel)", paper_value="Tx, Ty, Tz, Fz better (§V.E)",
        op="<", threshold=0.0),
    claims_engine.Order(
        "vg1_above_own_floor", "Beyond the paper: on Group 1's own sequence, the predicted input's DTW error is "
        "above that of the sequence's true input replayed (the command error resolved on one sequence)",
        beyond=True, names=("VG1", "true input"), descending=True),
)


def _undecidable(claim, why: str, ours=None, note: str = ""):
    """The claim as untestable, with the reason our data cannot decide it."""
    return claim._untestable(why, ours, note)


def _unless_capped(verdict, capped: list, cap: int):
    """``verdict``, or untestable (keeping its numbers) when a training it rests on ran into its
    epoch cap: the paper's networks are trained until early stopping ends them (§V.B), and one
    stopped by the cap may still be improving. ``capped``: (what, how many trainings) pairs."""
    if not capped:
        return verdict
    many = sum(k for _, k in capped) > 1
    names = [w for w, _ in capped]
    names = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    trained = "they are not trained networks" if many else "it is not a trained network"
    why = (f"{names} ran into {'their' if many else 'its'} cap of {cap} epochs before early stopping ended "
           f"{'them' if many else 'it'}, so {trained} in the paper's sense")
    return _undecidable(verdict.claim, why, verdict.ours, verdict.note)


def _capped(**models) -> list:
    """(what, how many) for each model (fit summary) of which some seed's training hit the epoch cap."""
    out = []
    for name, m in models.items():
        seeds = [s for s, early in zip(m["seeds"], m["stopped_early"]) if not early]
        if seeds:
            out.append((f"the {name}'s training{'s' if len(seeds) > 1 else ''} (seed{'s' if len(seeds) > 1 else ''} "
                        f"{', '.join(map(str, seeds))})", len(seeds)))
    return out


def _pct(xs) -> str:
    return ", ".join(f"{100 * x:.2f}" for x in xs)


def _sweep_claims(res: dict) -> list:
    """Fig. 4's three claims on the layer sweep (validation accuracy, per seed)."""
    cap = res["sweep_epochs"]
    sw = {kind: {r["layers"]: r["val_acc"] for r in res["sweep"] if r["kind"] == kind} for kind in ("MLP", "LSTM")}
    capped = {}
    for kind in ("MLP", "LSTM"):
        layers = [r["layers"] for r in res["sweep"] if r["kind"] == kind and not all(r["stopped_early"])]
        n = sum(1 for r in res["sweep"] if r["kind"] == kind and r["layers"] in layers for e in r["stopped_early"]
                if not e)
        capped[kind] = [(f"the {kind} sweep training{'s' if n > 1 else ''} of {', '.join(map(str, layers))} hidden "
                         f"layer{'s' if layers[-1] > 1 or len(layers) > 1 else ''}", n)] if layers else []
    notes = {kind: f"{kind} validation accuracy by hidden layers (per seed): "
                   + "; ".join(f"{k}: {_pct(v)} %" for k, v in sw[kind].items()) + "." for kind in sw}
    m_sw, l_sw = sw["MLP"], sw["LSTM"]
    out = [CLAIMS["mlp_saturates"].evaluate(m_sw, note=notes["MLP"])]
    shallow = CLAIMS["shallow_mlp_fits_poorly"]
    gaps = {f"{k} layer{'s' if k > 1 else ''}": list(np.subtract(m_sw[KNEE], m_sw[k]))
            for k in (1, 2) if k in m_sw and KNEE in m_sw}
    if KNEE not in m_sw or not gaps:
        means = {str(k): round(float(np.mean(v)), 4) for k, v in m_sw.items()}
        out.append(_undecidable(shallow, f"the sweep lacks the {KNEE}-layer MLP or MLPs of one or two layers",
                                means, notes["MLP"]))
    else:
        out.append(shallow.evaluate(gaps, note=f"Values: the {KNEE}-layer MLP's validation accuracy minus each "
                                                f"shallow one's, paired by seed. {notes['MLP']}"))
    if l_sw:
        out.append(CLAIMS["lstm_declines_with_depth"].evaluate(l_sw, note=notes["LSTM"]))
    else:  # the profile trains no LSTM sweep (sweep_lstm empty)
        out.append(CLAIMS["lstm_declines_with_depth"].not_run(
            "sweep_lstm is empty: to early stopping each LSTM depth costs several hundred seconds a seed "
            "here, more than the default's time; the paper profile sweeps 1-10 layers, figures/paper/02_batoid_fin"))
    kinds = ("MLP", "MLP", "LSTM")
    return [_unless_capped(v, capped[k], cap) for v, k in zip(out, kinds)]


def _accuracy(key: str, m: dict, cap: int):
    """``{key}_accuracy`` on the model summary ``m``."""
    v = CLAIMS[f"{key}_accuracy"].evaluate(
        m["test_acc"], note=f"Test accuracy per seed {_pct(m['test_acc'])} %, after "
                            f"{', '.join(map(str, m['epochs_run']))} epochs.")
    return _unless_capped(v, _capped(**{key.upper(): m}), cap)


def _lstm_claims(res: dict) -> list:
    """The claims that read the compared LSTM (:data:`LSTM_CLAIMS`): its accuracy, then the MLP
    against it in accuracy, epochs and training time."""
    mlp, lstm = res["mlp"], res["lstm"]
    cap, n = res["epochs"], len(mlp["seeds"])
    out = [_accuracy("lstm", lstm, cap)]
    out.append(_unless_capped(CLAIMS["mlp_ahead_of_lstm"].evaluate(
        {"MLP": mlp["test_acc"], "LSTM": lstm["test_acc"]},
        note=f"Test accuracy on one test set, {n} seeds each, paired by seed."), _capped(MLP=mlp, LSTM=lstm), cap))
    # speed: a capped LSTM's count is a lower bound, which only makes the claim harder; a capped MLP's is not
    lower = (f" The LSTM reached the cap of {cap} epochs in some seed: its count is a lower bound."
             if _capped(LSTM=lstm) else "")
    out.append(_unless_capped(CLAIMS["mlp_converges_faster"].evaluate(
        {"MLP": mlp["epochs_run"], "LSTM": lstm["epochs_run"]},
        note=f"Epochs run per seed, MLP {mlp['epochs_run']}, LSTM {lstm['epochs_run']}; best epochs "
             f"{[b + 1 for b in mlp['best_epoch']]} vs {[b + 1 for b in lstm['best_epoch']]}.{lower}"),
        _capped(MLP=mlp), cap))
    cost = res.get("epoch_cost_s") or {}
    c_m, c_l = cost.get("MLP"), cost.get("LSTM")
    work = res.get("multiply_adds", {})
    times = ({"MLP": None, "LSTM": None} if c_m is None or c_l is None else
             {"MLP": [e * c_m for e in mlp["epochs_run"]], "LSTM": [e * c_l for e in lstm["epochs_run"]]})
    out.append(_unless_capped(CLAIMS["mlp_trains_faster"].evaluate(
        times, note=("The per-epoch costs were not measured." if times["MLP"] is None else
                     f"Seconds, per seed: epochs run × one epoch's cost, {c_m:.3f} s (MLP) and {c_l:.3f} s (LSTM), "
                     "the minimum of 3 one-epoch fits each, taken in turns in the notebook's process. Counted work per "
                     f"window, one forward pass: {work.get('MLP', 0):,} vs {work.get('LSTM', 0):,} "
                     f"multiply-adds.{lower}")), _capped(MLP=mlp), cap))
    return out


def claims(res: dict) -> list:
    """The declared claims evaluated on the notebook's numbers (per-seed lists for the trained
    models, per-test lists for the validation groups): one engine Verdict each. A claim resting
    on a training that ran into its epoch cap comes out untestable (see :func:`_unless_capped`)."""
    mlp, lstm, raw = res["mlp"], res["lstm"], res["mlp_raw"]
    cap = res["epochs"]
    out = [_accuracy("mlp", mlp, cap)]
    out += _lstm_claims(res) if lstm is not None else [CLAIMS[cid].not_run(NO_LSTM) for cid in LSTM_CLAIMS]
    out += _sweep_claims(res)

    gain = np.subtract(mlp["test_acc"], raw["test_acc"])
    out.append(_unless_capped(CLAIMS["filter_improves_accuracy"].evaluate(
        {"filtered": mlp["test_acc"], "unfiltered": raw["test_acc"]},
        note=f"Test accuracy, paired by seed; gain per seed {_pct(gain)} points (the paper's 'about 15 %' read as "
             "points of accuracy; at 97 % a relative reading gives nearly the same)."
             + ("" if np.mean(gain) > 0 else
                f" Above {res['cutoff_hz']:g} Hz lie {100 * res['raw_band_share']:.1f} % of the recorded "
                f"F/T power but already {100 * res['clean_band_share']:.1f} % of the noise-free F/T's "
                "(means over channels): our sensor noise, fixed before any run, is weak next to the "
                "plant's own fast content, much weaker than the paper's Fig. 3 shows. The filter "
                "mostly reshapes the short inertial transients of the servo's speed reversals, which "
                "carry the change of ω: the brick-wall FFT cut rings (Gibbs) around them, visible in "
                "Fig. 3b, d. That this costs the accuracy is our reading, not tested separately.")),
        _capped(MLP=mlp, **{"unfiltered MLP": raw}), cap))

    pos, first = res["positions"], res["positions_first"]
    ratio = np.divide(pos["mean_before"], pos["mean_after"])
    out.append(_unless_capped(CLAIMS["eq10_cuts_deviation"].evaluate(
        {"after": pos["mean_after"], "before": pos["mean_before"]},
        note=f"Mean deviation (deg) over the test sequences, per MLP seed: before {_list(pos['mean_before'])}, "
             f"after {_list(pos['mean_after'])} (ratios {_list(ratio, 1)}); last node before "
             f"{_list(pos['last_before'])}. The paper's numbers are one sequence's (Fig. 6); our first test "
             f"sequence: {first['mean_before']:.2f} → {first['mean_after']:.2f}°, last node "
             f"{first['last_before']:.2f}°."
             + ("" if np.mean(ratio) >= CUT_FACTOR else
                " Our ω errors are not a pure drift: eq. 10 removes the end error, but the "
                "deviations of the middle nodes (a random walk) partly remain.")), _capped(MLP=mlp), cap))

    # Group 1 replays the first MLP seed's commands: its claims rest on that training
    first_mlp = {k: (v[:1] if isinstance(v, list) else v) for k, v in mlp.items()}
    capped_vg = _capped(MLP=first_mlp)  # the replayed seed
    v = res["validation"]
    q = {g: claims_engine.quantity(v[g]["overall"]) for g in GROUPS}  # groups unpaired: their own tests
    tests = (f"Intervals over the {len(v['vg1']['overall'])} tests of each group (each in a new tank state; "
             "Group 1 replays the first MLP seed's commands, as the paper replays its one model's), not over seeds.")
    g1, g2, g0 = (v[g]["overall_mean"] for g in GROUPS)
    out.append(_unless_capped(CLAIMS["vg1_above_vg2"].evaluate(
        {"VG1": q["vg1"], "VG2": q["vg2"]},
        note=f"Mean eq. 12 error over all channels scaled by their eq. 3 range, exact DTW: {g1:.2f} vs {g2:.2f} % "
             f"(fastdtw {v['vg1']['overall_mean_fast']:.2f} vs {v['vg2']['overall_mean_fast']:.2f}). {tests} The "
             "groups use different sequences, as in the paper, so their random errors differ too."), capped_vg, cap))
    d = claims_engine.difference(q["vg1"], q["vg2"], relative=True)  # VG2 / VG1 − 1
    share = claims_engine.Quantity(-d.mean, -d.hi, -d.lo, d.n)       # (VG1 − VG2) / VG1
    out.append(_unless_capped(CLAIMS["gap_small_against_random"].evaluate(
        share, note=f"Values: (VG1 − VG2) / VG1 with {g1:.2f} and {g2:.2f} %; interval from the two groups' "
                    f"intervals{'' if share.finite else ' (unbounded: the interval of VG1 reaches zero)'}. {tests}"
                    + (" Negative: Group 1 lies below Group 2, so the gap does not measure a command error; it "
                       "is the difference between two sequences' random errors." if share.mean < 0 else "")),
        capped_vg, cap))
    items, means = {}, []
    for g, label in (("vg1", "VG1"), ("vg2", "VG2")):
        ch = np.asarray(v[g]["channels"])
        worst_f = np.minimum(ch[:, 0], ch[:, 1])  # better than F_x and F_y: below the smaller of the two
        for j in (2, 3, 4, 5):
            items[f"{label} {CHANNELS[j]}"] = list(ch[:, j] - worst_f)
        means.append(f"{label} " + ", ".join(f"{c} {e:.1f}" for c, e in zip(CHANNELS, v[g]["channels_mean"])))
    out.append(_unless_capped(CLAIMS["torques_fz_match_better"].evaluate(
        items, note="Values: each channel's eq. 12 error minus the smaller of F_x's and F_y's in the same test "
                    f"(percentage points; below 0 is better). Means per channel (%): {'; '.join(means)}. {tests}"),
        capped_vg, cap))
    out.append(_unless_capped(CLAIMS["vg1_above_own_floor"].evaluate(
        {"VG1": q["vg1"], "true input": q["vg1_floor"]},
        note=f"Group 1's target replayed with the predicted and with its true commands: {g1:.2f} vs {g0:.2f} %. "
             f"{tests}"), capped_vg, cap))
    return out


def _list(xs, digits: int = 2) -> str:
    return "[" + ", ".join(f"{x:.{digits}f}" for x in xs) + "]"
