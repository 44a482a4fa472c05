"""Study 02's evaluation: the angular positions from predicted ω (sections V.C-D, eqs. 2 and 10)
and the force validation by replay and DTW (section V.E, eqs. 11-12, Figs. 7-8)."""

from __future__ import annotations

from dataclasses import asdict
from functools import partial

import numpy as np

from ... import metrics, parallel
from ...dataset import Episodes
from ...params import StudyParams
from ...plants.fin import FinParams, FinPlant
from ...seeds import child_seed, child_stream
from ...signals import fft_lowpass
from .data import FS, REST, angular_velocity, command_sequences, flap_period

ANGLE_LIMITS = (60.0, 120.0)         # deg: the clip of eq. 10
POSITION_KEYS = ("mean_before", "last_before", "mean_after", "last_after")
GROUPS = ("vg1", "vg2", "vg1_floor")


# -- positions (sections V.C-D, eqs. 2 and 10) -----------------------------------------------------
def integrate(omega: np.ndarray, T: float) -> np.ndarray:
    """Eq. 2 solved for the angles: θ_n = 90° + T Σ_{k≤n} ω_k, for each of the N nodes."""
    return REST + T * np.cumsum(np.atleast_2d(omega), axis=1)


def end_node_correction(theta_hat: np.ndarray) -> np.ndarray:
    """Eq. 10: θ'_n = θ_n + (n/N)·E_final with E_final = 90° − θ_N, then clipped to [60, 120]°."""
    theta_hat = np.atleast_2d(theta_hat)
    N = theta_hat.shape[1]
    e_final = REST - theta_hat[:, -1:]
    n = np.arange(1, N + 1)[None, :]
    return np.clip(theta_hat + n / N * e_final, *ANGLE_LIMITS)


def position_errors(theta_true, omega_pred, T: float) -> dict:
    """Mean and last-node |deviation| (deg) before and after eq. 10, per sequence (lists)."""
    before = integrate(omega_pred, T)
    after = end_node_correction(before)
    dev_b, dev_a = np.abs(before - theta_true), np.abs(after - theta_true)
    return {"mean_before": dev_b.mean(axis=1), "last_before": dev_b[:, -1], "mean_after": dev_a.mean(axis=1),
            "last_after": dev_a[:, -1], "theta_before": before, "theta_after": after}


def position_summary(theta_true: np.ndarray, omega_pred: np.ndarray, T: float) -> tuple[dict, dict]:
    """Sections V.C-D for every MLP seed: ``omega_pred`` is (seeds, sequences · flaps), the test
    windows in order. Returns ({"positions": the means over the test sequences, one per seed,
    "positions_first": the first seed's first sequence (Fig. 6)}, the first seed's
    :func:`position_errors` for the figure and the replay)."""
    theta_true = np.atleast_2d(theta_true)
    omega = np.asarray(omega_pred, float).reshape(-1, *theta_true.shape)
    per = [position_errors(theta_true, om, T) for om in omega]
    summary = {"positions": {k: [float(np.mean(p[k])) for p in per] for k in POSITION_KEYS},
               "positions_first": {k: float(per[0][k][0]) for k in POSITION_KEYS}}
    return summary, per[0]


# -- validation (section V.E, eqs. 11-12) ---------------------------------------------------------
def replay_commands(theta_after: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """The robot input from corrected angles: (θ', ω' by eq. 2)."""
    theta = np.atleast_2d(theta_after)
    return theta, angular_velocity(theta, T)


def _replays(job):
    plant_params, theta, omega, flap_samples, seed, pause_s = job
    run = FinPlant(FinParams(**plant_params)).dataset(theta, omega, flap_samples, seed=seed, pause_s=pause_s)
    return run.ft


def validation_runs(plant: FinPlant, P: StudyParams, vg1_cmd, vg2_theta, vg1_true_theta) -> dict:
    """Group 1: the predicted commands replayed ``n_repeats`` times. Group 2: a new input run
    2·``n_repeats`` times (test1, test2 pairs). Beyond the paper, the Group 1 target's own true
    commands replayed ``n_repeats`` times ("vg1_floor": the random error of that very sequence).
    Raw F/T (repeats, samples, 6) each; the three runs go through ``studylib.parallel.map``, each
    with the child seed ``child_seed(seed, "validation", group)`` (its tank state and noise)."""
    T = flap_period(P, plant)
    th1, om1 = vg1_cmd
    th2 = np.atleast_2d(vg2_theta)
    jobs = [(asdict(plant.params), np.repeat(th1, P.n_repeats, 0), np.repeat(om1, P.n_repeats, 0),
             P.flap_samples, child_seed(P.seed, "validation", "vg1"), P.pause_s),
            (asdict(plant.params), np.repeat(th2, 2 * P.n_repeats, 0),
             np.repeat(angular_velocity(th2, T), 2 * P.n_repeats, 0), P.flap_samples,
             child_seed(P.seed, "validation", "vg2"), P.pause_s)]
    th3 = np.atleast_2d(vg1_true_theta)
    jobs.append((asdict(plant.params), np.repeat(th3, P.n_repeats, 0),
                 np.repeat(angular_velocity(th3, T), P.n_repeats, 0), P.flap_samples,
                 child_seed(P.seed, "validation", "vg1_floor"), P.pause_s))
    ft1, ft2, ft3 = parallel.map(_replays, jobs, desc="validation runs")
    return {"vg1": ft1, "vg2_test1": ft2[0::2], "vg2_test2": ft2[1::2], "vg1_floor": ft3}


def lowpass_runs(runs: dict, P: StudyParams, fs: float = FS) -> dict:
    """Every replayed test of :func:`validation_runs` through the study's low-pass (as the data)."""
    return {k: np.stack([fft_lowpass(x, P.cutoff_hz, fs) for x in v]) for k, v in runs.items()}


def validation_replays(plant: FinPlant, P: StudyParams, first: dict, test_ep: Episodes) -> dict:
    """Section V.E's replays, low-passed (:func:`lowpass_runs`): Group 1 replays the first MLP
    seed's corrected angles of the first test sequence (``first``: the first seed's
    :func:`position_errors`) and their eq. 2 speeds; Group 2 a new command sequence (drawn from
    ``child_stream(seed, "validation", "vg2 commands")``); the floor the first test sequence's
    true commands (``test_ep``: the test sequences)."""
    T = flap_period(P, plant)
    vg1_cmd = replay_commands(first["theta_after"][:1], T)
    vg2_theta = command_sequences(1, P.n_flaps, child_stream(P.seed, "validation", "vg2 commands"))
    return lowpass_runs(validation_runs(plant, P, vg1_cmd, vg2_theta, test_ep.commands[:1]), P)


def dtw_error(target: np.ndarray, achieved: np.ndarray, method: str, radius: int) -> float:
    """Eq. 12 in %: DTW(target, achieved) / DTW(target, 0); the denominator is ‖target‖ exactly
    (against an all-zero sequence the diagonal path is optimal), so only the numerator is warped."""
    return 100.0 * metrics.dtw(target, achieved, method=method, radius=radius) / float(np.linalg.norm(target))


def dtw_errors(target: np.ndarray, achieved: np.ndarray, span: np.ndarray, radius: int) -> dict:
    """Eq. 12 errors by exact DTW per channel and overall (channels divided by their eq. 3 range,
    zero kept), and the overall one by fastdtw too (radius ``radius``, squared Euclidean local
    cost, eq. 11's root), the check of how far the approximation would move the numbers. fastdtw
    runs in pure Python here, about 0.5 s a call on a 41-flap sequence against 0.01-0.07 s for the
    exact C one, so it is not repeated on each channel."""
    scaled = target / span, achieved / span
    exact = [dtw_error(target[:, c], achieved[:, c], "exact", radius) for c in range(target.shape[1])]
    return {"exact": {"channels": exact, "overall": dtw_error(*scaled, "exact", radius)},
            "fast": {"overall": dtw_error(*scaled, "fast", radius)}}


def _pair_errors(pair, span, radius):
    target, achieved = pair
    return dtw_errors(target, achieved, span, radius)


def validation_errors(target: np.ndarray, filt: dict, span: np.ndarray, P: StudyParams) -> dict:
    """Eq. 12 for every test of the three groups, the pairs through ``studylib.parallel.map``
    (fastdtw is pure Python): Group 1 and its floor against ``target``, Group 2's test2 against
    its test1. Returns :func:`summarise_groups` of them."""
    pairs = {"vg1": [(target, a) for a in filt["vg1"]],
             "vg2": list(zip(filt["vg2_test1"], filt["vg2_test2"])),
             "vg1_floor": [(target, a) for a in filt["vg1_floor"]]}
    flat = [p for g in GROUPS for p in pairs[g]]
    errs = parallel.map(partial(_pair_errors, span=span, radius=P.dtw_radius), flat, desc="DTW")
    out, i = {}, 0
    for g in GROUPS:
        out[g] = errs[i:i + len(pairs[g])]
        i += len(pairs[g])
    return summarise_groups(out["vg1"], out["vg2"], out["vg1_floor"])


def summarise_groups(g1: list[dict], g2: list[dict], floor: list[dict]) -> dict:
    """Per group, eq. 12 by exact DTW (eq. 11 is the minimum over all warping paths): every test's
    overall and per-channel error and their means; fastdtw's overall errors beside them, and how
    far fastdtw's overall error lies from the exact one over all pairs of Groups 1 and 2."""
    def arr(g, method, key):
        return np.array([e[method][key] for e in g])

    out = {}
    for name, g in (("vg1", g1), ("vg2", g2), ("vg1_floor", floor)):
        out[name] = {"overall": arr(g, "exact", "overall").tolist(),
                     "channels": arr(g, "exact", "channels").tolist(),
                     "channels_mean": arr(g, "exact", "channels").mean(axis=0).tolist(),
                     "overall_mean": float(arr(g, "exact", "overall").mean()),
                     "overall_fast": arr(g, "fast", "overall").tolist(),
                     "overall_mean_fast": float(arr(g, "fast", "overall").mean())}
    fast = np.concatenate([arr(g, "fast", "overall") for g in (g1, g2)])
    exact = np.concatenate([arr(g, "exact", "overall") for g in (g1, g2)])
    rel = (fast - exact) / exact
    out["fastdtw_vs_exact"] = {"median_rel": float(np.median(rel)), "max_rel": float(rel.max()),
                               "min_rel": float(rel.min()), "pairs": int(rel.size)}
    return out
