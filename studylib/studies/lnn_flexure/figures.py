"""Study 01's tables and figures; each plot function is named after the file the notebook saves
it as (``plot_fig3`` → ``fig3.png``)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ...params import StudyParams
from .data import FIG5_WAVELENGTHS, Data, features, subsample, xy_of
from .evaluation import CONTROLLERS
from .models import Combined, WhiteBox, wb_force

# A line is drawn through at most about MAX_LINE_POINTS of its samples (every k-th): more points
# than the figure has pixel columns (10 in at 150 dpi) draw nothing more and swell the PDF
MAX_LINE_POINTS = 2000


def _stride(n: int, at_least: int = 1) -> slice:
    """Every k-th of n samples, k the smallest (and at least ``at_least``) that keeps about
    MAX_LINE_POINTS."""
    return slice(None, None, max(at_least, -(-n // MAX_LINE_POINTS)))


def table1_rows(t1: dict):
    header = ("model", "train MAE (N)", "validation MAE F_x (N)", "validation MAE F_y (N)", "validation MAE (N)")
    rows = [(k,) + tuple(t1[k][c] for c in ("train_mae", "val_mae_x", "val_mae_y", "val_mae"))
            for k in ("LNN", "LNN+FNN", "white box")]
    return header, rows


def study_rows(res: dict, key_label: str, test: bool = False):
    header = (key_label, "best val MAE (N)", "std over seeds (N)", "mean over seeds (N)", "train MAE (N)") + (
        ("test MAE (N)",) if test else ())
    rows = [(str(k), v["best_mae"], v["std"], v["mean"], v["train_mae"]) + ((v["test_mae"],) if test else ())
            for k, v in res.items()]
    if not rows:  # a study the profile does not train (lnn_studies, fnn_studies)
        rows = [("not trained in this profile (lnn_studies / fnn_studies)",) + ("—",) * (len(header) - 1)]
    return header, rows


def test_rows(test: dict):
    header = ("λ (s)", "LNN+FNN MAE, offset-corrected (N)", "white box MAE, offset-corrected (N)",
              "LNN+FNN offset F_x, F_y (N)", "LNN+FNN plain MAE (N)")
    rows = [(r["wavelength"], r["nn"], r["wb"], ", ".join(f"{x:.3g}" for x in r["nn_offset_xy"]), r["nn_plain"])
            for r in test["sets"]]
    rows.append(("mean", test["nn_mae"], test["wb_mae"], "", ""))
    return header, rows


def closed_loop_rows(cl: dict):
    header = ("controller", "RMS error q_1 (mrad)", "RMS error q_2 (mrad)", "reduction vs PD",
              "RMS F_ff (N)", "RMS F_fb (N)")
    rows = []
    for k, label in CONTROLLERS.items():
        c = cl[k]
        rows.append((label, 1e3 * c["rms_error_xy"][0], 1e3 * c["rms_error_xy"][1], c.get("reduction", 0.0),
                     float(np.sqrt(np.mean(np.square(c["rms_ff_xy"])))),
                     float(np.sqrt(np.mean(np.square(c["rms_fb_xy"]))))))
    return header, rows


def plot_paths(data: Data, plant):
    """The nine training paths in the plane and the inner workspace of the extrapolation test."""

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for d in data.train:
        xy = xy_of(d, plant)[_stride(len(d.t))]
        axes[0].plot(1e3 * xy[:, 0], 1e3 * xy[:, 1], lw=0.4, label=f"λ = {d.meta['wavelength']:g} s")
    axes[0].set_aspect("equal")
    axes[0].set_xlabel("x (mm)")
    axes[0].set_ylabel("y (mm)")
    axes[0].legend(fontsize=6, frameon=False, ncol=2)
    axes[0].set_title("End-effector paths of the nine data sets")
    d = data.train[0]
    k = _stride(len(d.t))
    axes[1].plot(d.t[k], np.degrees(d.q[k]), lw=0.7)
    axes[1].set_xlabel("t (s)")
    axes[1].set_ylabel("q (deg)")
    axes[1].set_title(f"Actuator angles, data set 1 (λ = {d.meta['wavelength']:g} s)")
    fig.tight_layout()
    return fig


PLOT_EVERY = 2  # Fig. 3 draws every 2nd of its samples (see plot_fig3)


def plot_fig3(data: Data, wb: WhiteBox, plant, P: StudyParams):
    """Fig. 3: q, q̇, q̈, F and the white-box misfit ΔF over the concatenated data sets."""

    d = data.all
    idx = subsample(len(d), P.wb_samples)
    dF = d.tau[idx] - wb_force(wb, plant, d, idx)
    x = np.arange(len(idx))
    # every PLOT_EVERY-th white-box sample at least (_stride): with 7,200 samples that is still more
    # points a line than the figure has pixel columns, and it keeps the PDF small
    k = _stride(len(idx), PLOT_EVERY)
    fig, axes = plt.subplots(5, 1, figsize=(10, 9), sharex=True)
    for ax, y, lab in zip(axes, (d.q[idx], d.qd[idx], d.qdd[idx], d.tau[idx], dF),
                          ("q (rad)", "q̇ (rad/s)", "q̈ (rad/s²)", "F (N)", "ΔF (N)")):
        ax.plot(x[k], y[k, 0], lw=0.5, label="x")
        ax.plot(x[k], y[k, 1], lw=0.5, label="y")
        ax.set_ylabel(lab)
    bounds = np.nonzero(np.diff(d.extras["set"][idx]))[0]
    for ax in axes:
        for b in bounds:
            ax.axvline(b, color="k", lw=0.4, alpha=0.4)
    axes[0].legend(frameon=False, fontsize=8, ncol=2)
    axes[-1].set_xlabel("sample (white-box samples of the nine data sets, concatenated)")
    fig.suptitle(f"Fig. 3: data and white-box misfit with r = {wb.rank} parameter combinations")
    fig.tight_layout()
    return fig


def plot_svd(wbm: dict):

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    s = np.asarray(wbm["singular_values"])
    axes[0].semilogy(np.arange(1, len(s) + 1), s, "o-")
    axes[0].set_xlabel("index")
    axes[0].set_ylabel("σ_i / σ_1 (columns scaled)")
    axes[0].set_title("Singular values of Φ (17 columns)")
    r = np.arange(1, len(wbm["residual_rms"]) + 1)
    axes[1].plot(r, wbm["residual_rms"], "o-")
    axes[1].axvline(wbm["rank"], color="C1", ls="--", label=f"r* = {wbm['rank']}")
    axes[1].axvline(12, color="k", ls=":", label="paper: 12")
    axes[1].set_xlabel("parameter combinations r")
    axes[1].set_ylabel("residual RMS (N)")
    axes[1].set_yscale("log")
    axes[1].legend(frameon=False)
    axes[1].set_title("Residual against r")
    fig.tight_layout()
    return fig


def _not_trained(ax, title: str) -> None:
    """An empty panel for a study that the profile does not train (``lnn_studies``, ``fnn_studies``)."""
    ax.text(0.5, 0.5, "not trained in this profile\n(the paper profile trains it)",
            ha="center", va="center", transform=ax.transAxes, fontsize=9, color="0.4")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=9)


def plot_studies_fig4(lnn: dict, fnn: dict):
    """The side studies: LNN activation, size and samples; FNN activation and size (train/val/test).
    A study the profile does not train gets an empty panel that says so."""

    fig, axes = plt.subplots(2, 3, figsize=(14, 7))
    for ax, res, title in ((axes[0, 0], lnn["activation"], "LNN activation (best ± std over seeds)"),
                           (axes[1, 0], fnn["activation"], "FNN activation")):
        if not res:
            _not_trained(ax, title)
            continue
        keys = list(res)
        ax.bar(keys, [res[k]["best_mae"] for k in keys], yerr=[res[k]["std"] for k in keys], capsize=4)
        ax.set_ylabel("validation MAE (N)")
        ax.set_title(title, fontsize=9)
    keys = list(lnn["size"])
    if keys:
        axes[0, 1].bar(keys, [lnn["size"][k]["best_mae"] for k in keys], yerr=[lnn["size"][k]["std"] for k in keys],
                       capsize=3)
        axes[0, 1].set_title("LNN size (layers x neurons)", fontsize=9)
        axes[0, 1].tick_params(axis="x", rotation=60, labelsize=7)
    else:
        _not_trained(axes[0, 1], "LNN size (layers x neurons)")
    n = sorted(lnn["samples"])
    if n:
        axes[0, 2].errorbar([lnn["samples_train"][k] for k in n], [lnn["samples"][k]["best_mae"] for k in n],
                            yerr=[lnn["samples"][k]["std"] for k in n], marker="o", capsize=3)
        axes[0, 2].axvline(14000, color="k", ls=":", label="paper: 14,000")
        axes[0, 2].set_xscale("log")
        axes[0, 2].set_xlabel("training samples")
        axes[0, 2].set_title("LNN: MAE against samples", fontsize=9)
        axes[0, 2].legend(frameon=False)
    else:
        _not_trained(axes[0, 2], "LNN: MAE against samples")
    keys = list(fnn["size"])
    if keys:
        x = np.arange(len(keys))
        for k, (part, lab) in enumerate((("train_mae", "train"), ("best_mae", "validation"), ("test_mae", "test"))):
            axes[1, 1].bar(x + (k - 1) * 0.27, [fnn["size"][c][part] for c in keys], 0.27, label=lab)
        axes[1, 1].set_xticks(x, keys, rotation=60, fontsize=7)
        axes[1, 1].legend(frameon=False, fontsize=8)
        axes[1, 1].set_title("FNN size: train / validation / test MAE", fontsize=9)
    else:
        _not_trained(axes[1, 1], "FNN size: train / validation / test MAE")
    n = sorted(fnn["samples"])
    if n:
        for part, lab in (("train_mae", "train"), ("best_mae", "validation"), ("test_mae", "test")):
            axes[1, 2].plot(n, [fnn["samples"][k][part] for k in n], "o-", label=lab)
        axes[1, 2].set_xscale("log")
        axes[1, 2].set_xlabel("samples (before the 70/30 split)")
        axes[1, 2].set_title("Fig. 4: FNN MAE against samples", fontsize=9)
        axes[1, 2].legend(frameon=False)
    else:
        _not_trained(axes[1, 2], "Fig. 4: FNN MAE against samples")
    for ax in axes.ravel():
        if ax.get_yticks().size:
            ax.set_ylabel("MAE (N)")
    fig.tight_layout()
    return fig


def plot_fig5(data: Data, combined: Combined):
    """Fig. 5: estimated (LNN+FNN) and measured forces on the λ = 7.0 and 0.5 test trajectories."""

    fig, axes = plt.subplots(2, 2, figsize=(11, 5.5), sharex="col")
    for j, lam in enumerate(FIG5_WAVELENGTHS):
        ds = next(d for d in data.test if abs(d.meta["wavelength"] - lam) < 1e-9)
        Fh = combined.predict(ds)
        for c, name in enumerate(("F_x", "F_y")):
            ax = axes[c, j]
            k = _stride(len(ds.t))
            ax.plot(ds.t[k], ds.tau[k, c], lw=0.8, label="measured")
            ax.plot(ds.t[k], Fh[k, c], lw=0.8, ls="--", label="LNN+FNN")
            ax.set_ylabel(f"{name} (N)")
            if c == 0:
                ax.set_title(f"test trajectory λ = {lam:g} s")
        axes[1, j].set_xlabel("t (s)")
    axes[0, 0].legend(frameon=False, fontsize=8)
    fig.suptitle("Fig. 5: estimated vs measured actuator forces")
    fig.tight_layout()
    return fig


def plot_fig6_fig7(cl: dict):
    """Fig. 6 (FF vs FB with the LNN+FNN feedforward) and Fig. 7 (tracking error of each controller)."""

    fig, axes = plt.subplots(2, 2, figsize=(12, 6), sharex=True)
    tr = cl["pd_nn"]["trace"]
    for c in range(2):
        axes[c, 0].plot(tr["t"], tr["F_ff"][:, c], lw=0.8, label="FF (LNN+FNN)")
        axes[c, 0].plot(tr["t"], tr["F_fb"][:, c], lw=0.8, label="FB (PD)")
        axes[c, 0].set_ylabel(f"F_{'xy'[c]} (N)")
        for k, label in CONTROLLERS.items():
            t = cl[k]["trace"]
            axes[c, 1].plot(t["t"], 1e3 * (t["q"][:, c] - t["q_ref"][:, c]), lw=0.7, label=label)
        axes[c, 1].set_ylabel(f"q_{c + 1} − q_ref (mrad)")
    axes[0, 0].legend(frameon=False, fontsize=8)
    axes[0, 1].legend(frameon=False, fontsize=8)
    axes[0, 0].set_title("Fig. 6: feedforward and feedback forces")
    axes[0, 1].set_title("Fig. 7: tracking error, λ = 4.0 reference")
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    fig.tight_layout()
    return fig


def plot_extrapolation(data: Data, ex: dict, lnn: dict, plant, P: StudyParams):
    """Test MAE against the distance from the workspace's centre for the inner-trained LNN and
    plain FNN; an empty panel that says so when the profile does not train them (``ex`` empty)."""

    if not ex:
        fig, ax = plt.subplots(figsize=(6.5, 3.8))
        _not_trained(ax, "Extrapolation: trained inside the circle only")
        return fig
    t = data.test_all
    xy = xy_of(t, plant)
    r = np.linalg.norm(xy, axis=1)
    X = features(t)
    bins = np.linspace(0, r.max() * 1.0001, 13)
    mid = (bins[1:] + bins[:-1]) / 2
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for name, label in (("lnn", "LNN"), ("fnn", "plain FNN (same size)")):
        e = np.abs(t.tau - lnn["extrap"][name]["model"].predict(X)).mean(axis=1)
        vals = [e[(r >= a) & (r < b)].mean() if np.any((r >= a) & (r < b)) else np.nan
                for a, b in zip(bins[:-1], bins[1:])]
        ax.plot(1e3 * mid, vals, "o-", label=f"{label}: growth {ex[name]['growth']:.2f}×")
    ax.axvline(1e3 * ex["radius_m"], color="k", ls=":", label="edge of the training region")
    ax.set_yscale("log")
    ax.set_xlabel("end-effector distance from the centre (mm)")
    ax.set_ylabel("MAE on the test trajectories (N)")
    ax.set_title("Extrapolation: trained inside the circle only")
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    return fig
