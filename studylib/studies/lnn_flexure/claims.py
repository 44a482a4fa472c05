"""Study 01's claims: each declared once (``CLAIMS``, fixed before any run) and scored by the
shared engine (:mod:`studylib.claims`) from the stages' results (:func:`claims`)."""

from __future__ import annotations

import numpy as np

from ... import claims as claims_engine
from .models import RESIDUAL_TOL


# == the scorecard ================================================================================
# Every test below is declared before any run. Where the paper gives a number it is quoted; where it
# gives only words ("hardly changes", "much smaller") the number is ours, chosen when the study was
# first written and never moved after a result.
FLAT = 0.15       # "increases" / "hardly changes" / "clearly advantageous" (§3.3, §3.4): a change beyond
                  # 15 % of the curve's value counts as a change (the paper gives no number)
FB_SMALL = 0.2    # §3.6 "significantly smaller than the estimated feedforward": RMS F_fb / RMS F_ff
                  # below 0.2 (the paper gives no number)
REDUCTION = 0.90  # §3.6 "reduce the tracking error with more than 90%"
VAL_PERCENT = 0.02  # §3.4, Table 1 "the errors in both forces are comparable and are below 2%"
MISFIT = 0.10     # §3.2 "The force misfit is less than about 10% compared to the actual force"
# ... "somewhat larger than expected beforehand": the paper reports a misfit of about 10 %, not a bound
# that a perfect model would also meet. The test declared before any run (commit 8d7d0dc and earlier):
MISFIT_FACTOR = 3.0  # RMS ΔF / RMS F within a factor 3 of 0.10
LNN_FLAT_FROM, LNN_FLAT_TO = 14_000, 35_000  # §3.3 "hardly changes when using 14,000 or 35,000 samples"

CLAIMS = claims_engine.declare(
    claims_engine.Threshold(
        "wb_identifiable",
        f"At most 12 of the white box's 17 parameters (13 physical, 2×2 offsets) are identifiable: with more "
        f"than r* combinations the residual stays within {RESIDUAL_TOL:.0%} of the full fit's (§3.2)",
        paper_value=12, op="<=", threshold=12),
    claims_engine.Band(
        "wb_misfit_10pct",
        "The white box's force misfit is about 10 % of the force, larger than expected (§3.2, Fig. 3): "
        f"RMS ΔF / RMS F within a factor {MISFIT_FACTOR:g} of 0.10",
        paper_value=MISFIT, lo=MISFIT / MISFIT_FACTOR, hi=MISFIT * MISFIT_FACTOR),
    claims_engine.Choice(
        "lnn_tanh_preferred",
        "Of softplus, sigmoid, ReLU and tanh on a 6 × 32 LNN, tanh is the one to prefer (§3.3): its seeds "
        "give the lowest validation MAE, beyond the seed spread",
        paper_value="tanh", expected="tanh", better="lower"),
    claims_engine.Choice(
        "lnn_size_8x32",
        "Of the LNN size grid (tanh), 8 hidden layers of 32 neurons give the lowest validation MAE (§3.3)",
        paper_value="8x32", expected="8x32", better="lower"),
    claims_engine.Trend(
        "lnn_flat_above_14k",
        f"The LNN's MAE rises when fewer than 14,000 training samples are used and hardly changes from "
        f"14,000 to 35,000 (§3.3; a change is one beyond ±{FLAT:.0%}; every count scored on one common "
        "validation set)",
        paper_value=[LNN_FLAT_FROM, LNN_FLAT_TO], shape="levels_off", direction="decreasing",
        knee=LNN_FLAT_FROM, tol=FLAT, relative=True),
    claims_engine.Every(
        "fnn_large_overfits",
        "Large FNNs overfit (§3.4): the grid's largest net has a lower training and validation MAE than the "
        "chosen net but a higher MAE on the separate test trajectories (each a per-seed difference, "
        "positive when the claim's side holds)",
        paper_value="lower train/validation MAE, higher test MAE", op=">", threshold=0.0),
    claims_engine.Choice(
        "fnn_tanh_preferred",
        "Of the activations §3.3 names (softplus, sigmoid, ReLU, tanh), tanh is the one to prefer for the "
        "3 × 16 residual FNN (§3.4): its seeds give the lowest validation MAE, beyond the seed spread",
        paper_value="tanh", expected="tanh", better="lower"),
    claims_engine.Trend(
        "fnn_more_samples_help",
        f"More samples help the FNN (§3.4, Fig. 4): its MAE on the test trajectories falls by more than "
        f"{FLAT:.0%} from the fewest samples to the most",
        paper_value="MAE falls with samples", shape="decreasing", tol=FLAT, relative=True),
    claims_engine.Every(
        "table1_lnn_fnn_best",
        "Table 1: adding the FNN lowers the LNN's validation MAE, and LNN+FNN's is below the white box's "
        "(per-seed differences, positive when LNN+FNN is lower)",
        paper_value="LNN+FNN lowest", op=">", threshold=0.0),
    claims_engine.Every(
        "table1_below_2pct",
        "Table 1: the LNN+FNN validation MAE of each force is below 2 % (of that force's peak |F|)",
        paper_value=VAL_PERCENT, op="<", threshold=VAL_PERCENT),
    claims_engine.Order(
        "test_nn_below_wb",
        "On the ten test trajectories the networks' offset-corrected MAE is below the white box's (§3.5)",
        paper_value=[0.0505, 0.0794], names=("LNN+FNN", "white box")),
    claims_engine.Every(
        "ff_cuts_error_90pct",
        "Both feedforwards, white box and LNN+FNN, cut the RMS tracking error by more than 90 % against PD "
        "alone (§3.6)",
        paper_value=REDUCTION, op=">", threshold=REDUCTION),
    claims_engine.Threshold(
        "fb_much_smaller",
        f"With the LNN+FNN feedforward the feedback force is much smaller than the feedforward (§3.6, "
        f"Fig. 6; RMS F_fb / RMS F_ff below {FB_SMALL:g})",
        paper_value="much smaller (Fig. 6)", op="<", threshold=FB_SMALL),
    claims_engine.Order(
        "lnn_extrapolates_better",
        "Beyond the paper (its motivation, not a result it reports): trained on the inner workspace only, "
        "the LNN's error grows less outside it than a plain FNN's of the same size (growth = outer MAE / "
        "inner MAE on the test trajectories)",
        beyond=True, names=("LNN", "plain FNN")),
)


def _n_weights(label: str) -> int:
    """Rough size of an "LxN" net (hidden-to-hidden weights dominate): L·N²."""
    layers, neurons = (int(x) for x in label.split("x"))
    return layers * neurons ** 2


def _g(x) -> str:
    return f"{x:.3g}"


def _seeds_text(xs) -> str:
    return "/".join(f"{x:.3g}" for x in xs)


# the note of a side study that the profile leaves out (``lnn_studies``, ``fnn_studies``)
NOT_TRAINED = ("the LNN {} study is not in this profile's lnn_studies (at the paper's 60 epochs the LNN side "
               "studies cost about eight trainings of the chosen LNN); the paper profile trains it, "
               "figures/paper/01_lnn_flexure")
FNN_NOT_TRAINED = ("the FNN {} study is not in this profile's fnn_studies (left out for the profile's time); the "
                   "paper profile trains it, figures/paper/01_lnn_flexure")


def _activation_note(res: dict) -> str:
    lowest = min(res, key=lambda a: res[a]["best_mae"])
    steady = min(res, key=lambda a: res[a]["std"])
    return ("Validation MAE per seed (N): " + "; ".join(f"{a} {_seeds_text(v['mae_seeds'])}" for a, v in res.items())
            + f". The paper's own reading (best of the seeds, then the smallest std) has no interval: here the "
            f"lowest best-of-seeds MAE is {lowest}'s ({_g(res[lowest]['best_mae'])} N) and the smallest std "
            f"{steady}'s ({res[steady]['std']:.2g} N).")


def _fnn_size_claim(fnn: dict):
    """``fnn_large_overfits`` on the FNN size study: the grid's largest net against the chosen one,
    per seed; not run where the profile trains no size study."""
    fs = fnn["size"]
    if not fs:
        return CLAIMS["fnn_large_overfits"].not_run(FNN_NOT_TRAINED.format("size"))
    chosen = f"{fnn['main_layers']}x{fnn['main_neurons']}"
    largest = max(fs, key=_n_weights)
    if chosen not in fs or largest == chosen:
        return CLAIMS["fnn_large_overfits"].evaluate(
            {}, note=f"The grid has no net larger than the chosen {chosen} beside it.")
    a, b = fs[largest], fs[chosen]
    items = {"training (chosen − large)": list(np.subtract(b["train_mae_seeds"], a["train_mae_seeds"])),
             "validation (chosen − large)": list(np.subtract(b["mae_seeds"], a["mae_seeds"])),
             "test (large − chosen)": list(np.subtract(a["test_mae_seeds"], b["test_mae_seeds"]))}
    note = (f"Largest {largest} vs chosen {chosen}, mean over seeds (N): training "
            f"{_g(np.mean(a['train_mae_seeds']))} vs {_g(np.mean(b['train_mae_seeds']))}, validation "
            f"{_g(np.mean(a['mae_seeds']))} vs {_g(np.mean(b['mae_seeds']))}, test {_g(np.mean(a['test_mae_seeds']))} "
            f"vs {_g(np.mean(b['test_mae_seeds']))}. Each is a residue of the chosen LNN; train and validation "
            "on the same study subset, test on the ten test trajectories.")
    return CLAIMS["fnn_large_overfits"].evaluate(items, note=note)


def claims(wbm: dict, lnn: dict, fnn: dict, t1: dict, test: dict, cl: dict, ex: dict) -> list:
    """The scorecard: one engine verdict per declared claim (``CLAIMS``), from the stages' results;
    the learned models' quantities per seed (lists), so the engine gives each its interval."""
    out = []
    # -- white box (deterministic)
    r = wbm["rank"]
    out.append(CLAIMS["wb_identifiable"].evaluate(r, note=(
        f"r* = {r}; singular values of the column-scaled Φ relative to the largest: smallest "
        f"{min(wbm['singular_values']):.2g}; residual RMS at r*: {wbm['residual_rms'][r - 1]:.3g} N, with all 17: "
        f"{wbm['residual_rms'][-1]:.3g} N.")))
    peak, misfit = wbm["misfit_peak_ratio_xy"], float(wbm["misfit_ratio"])
    claim = CLAIMS["wb_misfit_10pct"]
    where = ("below the band: our plant's unmodelled effects are smaller than the real set-up's" if misfit < claim.lo
             else "above the band: the white box misses more than the paper's" if misfit > claim.hi
             else f"inside the band, {misfit / MISFIT:.2g} times the paper's 10 %")
    out.append(claim.evaluate(misfit, note=(
        f"Peak |ΔF| / peak |F| per force: F_x {peak[0]:.3g}, F_y {peak[1]:.3g}. The paper's words are \"less than "
        "about 10 %\" and \"somewhat larger than expected\": a misfit near 10 %, which a near-perfect model does "
        f"not reproduce. Ours is {misfit:.3g}, {where}.")))
    # -- LNN side studies (per seed, same data and seeds within a grid: paired); a study the
    # profile does not train (``lnn_studies``) is untestable, and said so
    act, size, smp = lnn["activation"], lnn["size"], lnn["samples"]
    if act:
        out.append(CLAIMS["lnn_tanh_preferred"].evaluate({a: v["mae_seeds"] for a, v in act.items()},
                                                     note=_activation_note(act)))
    else:
        out.append(CLAIMS["lnn_tanh_preferred"].not_run(NOT_TRAINED.format("activation")))
    if size:
        out.append(CLAIMS["lnn_size_8x32"].evaluate({k: v["mae_seeds"] for k, v in size.items()}, note=(
            "Validation MAE per seed (N): " + "; ".join(f"{k} {_seeds_text(v['mae_seeds'])}" for k, v in size.items())
            + ". The paper reads the best of 10 seeds; the engine compares the seeds' means with their interval.")))
    else:
        out.append(CLAIMS["lnn_size_8x32"].not_run(NOT_TRAINED.format("size")))
    if smp:
        nominal = lnn["samples_nominal"]
        curve = {nominal[n]: smp[n]["eval_mae_seeds"] for n in sorted(smp)}
        out.append(CLAIMS["lnn_flat_above_14k"].evaluate(curve, note=(
            f"MAE per seed on the common validation set ({lnn['n_eval']} samples) by training samples: "
            + "; ".join(f"{lnn['samples_train'][n]} {_seeds_text(smp[n]['eval_mae_seeds'])} N" for n in sorted(smp))
            + " (x is the nominal 70 % of each count).")))
    else:
        out.append(CLAIMS["lnn_flat_above_14k"].not_run(NOT_TRAINED.format("sample-count")))
    # -- FNN side studies; one the profile does not train (``fnn_studies``) is untestable, and said so
    out.append(_fnn_size_claim(fnn))
    fa = fnn["activation"]
    out.append(CLAIMS["fnn_tanh_preferred"].evaluate({a: v["mae_seeds"] for a, v in fa.items()}, note=(
        _activation_note(fa) + " The paper does not list the activations it tried for the FNN; these are the four "
        "of its LNN study (§3.4 says it follows a similar procedure).")) if fa else
        CLAIMS["fnn_tanh_preferred"].not_run(FNN_NOT_TRAINED.format("activation")))
    fsm = fnn["samples"]
    out.append(CLAIMS["fnn_more_samples_help"].evaluate({n: fsm[n]["test_mae_seeds"] for n in sorted(fsm)}, note=(
        "Test MAE per seed by samples (N): " + "; ".join(f"{n} {_seeds_text(fsm[n]['test_mae_seeds'])}"
                                                       for n in sorted(fsm))
        + ". Test, not validation: the ten test trajectories are one set for every count, where each count's "
        "validation samples are its own.")) if fsm else
        CLAIMS["fnn_more_samples_help"].not_run(FNN_NOT_TRAINED.format("sample-count")))
    # -- Table 1: the chosen LNN (best of its seeds) with each seed of the chosen FNN
    seeds = t1["LNN+FNN per seed"]
    L, W = t1["LNN"]["val_mae"], t1["white box"]["val_mae"]
    out.append(CLAIMS["table1_lnn_fnn_best"].evaluate(
        {"LNN − LNN+FNN": [L - x for x in seeds["val_mae"]], "white box − LNN+FNN": [W - x for x in seeds["val_mae"]]},
        note=f"Validation MAE (N): LNN {_g(L)}, white box {_g(W)}, LNN+FNN per FNN seed {_seeds_text(seeds['val_mae'])} "
             "(on the chosen LNN, the best of its seeds: the interval covers the FNN's seeds)."))
    px, py = t1["peak_force_xy"]
    out.append(CLAIMS["table1_below_2pct"].evaluate(
        {"F_x": [x / px for x in seeds["val_mae_x"]], "F_y": [y / py for y in seeds["val_mae_y"]]},
        note=f"Peak |F_x|, |F_y| {_g(px)}, {_g(py)} N; validation MAE per FNN seed F_x {_seeds_text(seeds['val_mae_x'])}, "
             f"F_y {_seeds_text(seeds['val_mae_y'])} N."))
    # -- offline test
    out.append(CLAIMS["test_nn_below_wb"].evaluate({"LNN+FNN": test["nn_mae_seeds"], "white box": test["wb_mae"]}, note=(
        f"Offset-corrected MAE, mean of the ten sets (N): LNN+FNN per FNN seed {_seeds_text(test['nn_mae_seeds'])}, "
        f"white box {_g(test['wb_mae'])}; ratio {test['ratio']:.3g} with the chosen seed (paper 0.0505 / 0.0794 = "
        "0.64).")))
    # -- closed loop
    ps = cl["pd_nn_seeds"]
    out.append(CLAIMS["ff_cuts_error_90pct"].evaluate({"white box": cl["pd_wb"]["reduction"], "LNN+FNN": ps["reduction"]},
                                                  note=(
        f"RMS tracking error (mrad): PD alone {1e3 * cl['pd']['rms_error']:.3g}, white box "
        f"{1e3 * cl['pd_wb']['rms_error']:.3g}, LNN+FNN per FNN seed {_seeds_text(1e3 * np.asarray(ps['rms_error']))}.")))
    out.append(CLAIMS["fb_much_smaller"].evaluate(ps["fb_over_ff"], note=(
        f"Per FNN seed {_seeds_text(ps['fb_over_ff'])}; with the white-box feedforward {_g(cl['pd_wb']['fb_over_ff'])}.")))
    # -- extrapolation (beyond the paper)
    if ex:
        gl, gf = ex["lnn"]["growth_seeds"], ex["fnn"]["growth_seeds"]
        lo, fo = np.mean(ex["lnn"]["outer_mae_seeds"]), np.mean(ex["fnn"]["outer_mae_seeds"])
        out.append(CLAIMS["lnn_extrapolates_better"].evaluate({"LNN": gl, "plain FNN": gf}, note=(
            f"Growth per seed: LNN {_seeds_text(gl)}, FNN {_seeds_text(gf)}. Inner / outer MAE, mean over seeds: LNN "
            f"{_g(np.mean(ex['lnn']['inner_mae_seeds']))} / {_g(lo)} N, FNN {_g(np.mean(ex['fnn']['inner_mae_seeds']))} / "
            f"{_g(fo)} N; inner radius {1e3 * ex['radius_m']:.3g} mm."
            + (f" In absolute terms the LNN is worse outside: {lo / fo:.2g}× the FNN's outer error." if lo > fo else ""))))
    else:
        out.append(CLAIMS["lnn_extrapolates_better"].not_run(NOT_TRAINED.format("extrapolation")))
    return out
