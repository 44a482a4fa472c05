"""Study 06's figures and tables, each function named after the file the notebook saves."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

from ...claims import quantity
from .claims import tracking_points
from .data import RIGS
from .models import TITLES

FLOOR = 1e-4  # NRMSE below this (an exact model on its own data) is drawn at it, marked as clipped
_MARKERS = {"wrist": "o", "mico": "s", "fetch": "^", "flexure": "D", "arm2r": "v"}
_COLOURS = {"mlp": "C0", "lstm": "C4", "lm": "C2", "rbf": "C3", "delan": "C1", "delan_friction": "C5",
            "delan_fnn": "C6", "residual": "C9", "gan": "C8", "exact": "k"}


def protocol_rows(P) -> tuple[list, list]:
    """The protocol, as a table the notebook shows before any result."""
    rows = [
        ("plants", ", ".join(RIGS[p].title for p in P.plants)),
        ("references", f"eq. 5 smooth random functions (paper 01), one a joint, peak {P.amplitude:g} × the "
                       "joint's half range about its centre"),
        ("training runs", f"{P.n_train} × {P.duration:g} s at wavelengths {', '.join(f'{w:g}' for w in P.train_wavelengths)} s"),
        ("validation / test / OOD run", f"{P.test_duration:g} s each at {P.val_wavelength:g} / {P.test_wavelength:g} / "
                                        f"{P.ood_wavelength:g} s (OOD: faster than any training run)"),
        *((f"{RIGS[p].title}: band", f"its wavelengths × {RIGS[p].time_scale:g} ("
           f"{', '.join(f'{w * RIGS[p].time_scale:g}' for w in P.train_wavelengths)} s training, "
           f"{P.ood_wavelength * RIGS[p].time_scale:g} s OOD): at the common band its passive joint is held "
           "by its bearing friction") for p in P.plants if RIGS[p].time_scale != 1.0),
        ("logging", f"every {P.record_dt * 1e3:g} ms: q, q̇, q̈ of the step, commanded τ"),
        ("data collection", f"PD at {P.data_bandwidth:g} rad/s + the exact model as feedforward (the 2R arm: "
                            "PD on its actuated joint alone; its passive joint's τ = 0 is logged)"),
        ("training sizes", ", ".join(f"{n:,}" for n in P.sample_sizes) + " samples of the training pool"),
        ("seeds", f"{P.n_seeds} a learner"),
        ("networks", f"MLP, DeLaN (its network of q) and the FNNs beside it {P.layers} × {P.hidden} tanh; LSTM 1 × "
                     f"{P.hidden} on the last {P.history} samples; LM-MLP 1 × {P.lm_hidden} tanh; RBF {P.rbf_centers} "
                     f"units; DeLaN ∥ FNN penalty {P.fnn_penalty:g}"),
        ("stopping rule", f"Adam lr {P.lr:g}, batch {P.batch_size}, ≤ {P.max_epochs} epochs, early stop after "
                          f"{P.patience} epochs without a better validation loss; LM: max_fail {P.lm_max_fail}, "
                          f"≤ {P.lm_max_epochs} epochs; RBF: closed form"),
        ("metric", "NRMSE: per joint RMSE / std of the measured torque on that run, averaged over the "
                   "actuated joints"),
        ("closed loop", f"PD at {P.track_bandwidth:g} rad/s + each model's feedforward along the test reference "
                        "(the 2R arm: along the motion its test run made)"),
    ]
    return ["item", "this profile"], rows


def _grid(m: dict, part: str) -> tuple[list, list, np.ndarray]:
    n = str(max(m["sample_sizes"]))
    rows = [*m["learners"], "exact"]
    G = np.full((len(rows), len(m["plants"])), np.nan)
    for j, p in enumerate(m["plants"]):
        for i, lr in enumerate(rows):
            G[i, j] = m["exact"][p][part] if lr == "exact" else np.mean(m["nrmse"][p][lr][n][part])
    return rows, m["plants"], G


def plot_nrmse_heatmap(m: dict):
    """Learners × plants, test NRMSE in and out of distribution (largest training size, seed means)."""
    grids = [_grid(m, part) for part in ("test", "ood")]
    # 0.8 in a plant column keeps the cells' numbers apart; the learners are named on the left only
    fig, axes = plt.subplots(1, 2, figsize=(3.6 + 1.6 * len(grids[0][1]), 3.8), constrained_layout=True,
                             sharey=True)
    vals = np.concatenate([g[2].ravel() for g in grids])
    vals = vals[np.isfinite(vals) & (vals > 0)]
    norm = LogNorm(vmin=max(vals.min(), 1e-4), vmax=max(vals.max(), 1e-3)) if vals.size else None
    for ax, (rows, cols, G), title in zip(axes, grids, ("in distribution (test run)", "out of distribution (faster run)")):
        im = ax.imshow(np.where(G > 0, G, np.nan), norm=norm, cmap="viridis_r", aspect="auto")
        ax.set_xticks(range(len(cols)), [RIGS[c].name for c in cols])
        if ax is axes[0]:
            ax.set_yticks(range(len(rows)), [TITLES[r] for r in rows])
        else:
            ax.tick_params(axis="y", left=False)
        for i in range(G.shape[0]):
            for j in range(G.shape[1]):
                ax.text(j, i, f"{G[i, j]:.3g}", ha="center", va="center", fontsize=8,
                        color="white" if norm is not None and norm(G[i, j]) > 0.6 else "black")
        ax.set_title(title)
        ax.grid(False)
    fig.colorbar(im, ax=axes, label="NRMSE (torque RMSE / std, joint mean)")
    fig.suptitle(f"Every learner on every plant, {int(max(m['sample_sizes'])):,} training samples, "
                 f"mean of {m['n_seeds']} seeds")
    return fig


def plot_sample_efficiency(m: dict):
    """Test NRMSE against training samples, one panel a plant, mean and 95 % interval over seeds."""
    plants = m["plants"]
    fig, axes = plt.subplots(1, len(plants), figsize=(3.6 * len(plants) + 2.6, 3.4), layout="constrained",
                             squeeze=False)
    sizes = m["sample_sizes"]
    for ax, p in zip(axes[0], plants):
        for lr in m["learners"]:
            qs = [quantity(m["nrmse"][p][lr][str(n)]["test"]) for n in sizes]
            mean = np.array([q.mean for q in qs])
            ax.plot(sizes, mean, "o-", color=_COLOURS[lr], label=TITLES[lr])
            ax.fill_between(sizes, [q.lo for q in qs], [q.hi for q in qs], color=_COLOURS[lr], alpha=0.2)
        ex = m["exact"][p]["test"]
        ax.axhline(max(ex, FLOOR), color="k", ls="--", lw=1,
                   label=TITLES["exact"] + (f" (≈ 0, drawn at {FLOOR:g})" if ex < FLOOR else ""))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("training samples")
        ax.set_title(RIGS[p].title)
    axes[0][0].set_ylabel("test NRMSE")
    handles, labels = [], []
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, fontsize=8, loc="outside right center")
    fig.suptitle("Sample efficiency (shaded: 95 % interval over seeds)")
    return fig


def plot_tracking_vs_offline(m: dict):
    """Closed-loop tracking error (relative to PD alone) against offline test NRMSE, one point per
    (learner, plant)."""
    fig, ax = plt.subplots(figsize=(8.4, 4.2), layout="constrained")
    for p, lr, x, y in tracking_points(m):
        ax.scatter(x, y, marker=_MARKERS.get(p, "o"), color=_COLOURS[lr], s=40)
    clipped = False
    for p in m["plants"]:
        x = m["exact"][p]["test"]
        clipped |= x < FLOOR
        ax.scatter(max(x, FLOOR), m["tracking"][p]["exact"] / m["tracking"][p]["pd"],
                   marker=_MARKERS.get(p, "o"), color="k", s=40)
    ax.axhline(1.0, color="grey", ls=":", lw=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("offline test NRMSE")
    ax.set_ylabel("tracking RMSE / PD alone")
    handles = [plt.Line2D([], [], ls="", marker="o", color=_COLOURS[lr],
                          label=TITLES[lr] + (f" (NRMSE < {FLOOR:g} drawn at it)" if lr == "exact" and clipped else ""))
               for lr in [*m["learners"], "exact"]]
    handles += [plt.Line2D([], [], ls="", marker=_MARKERS.get(p, "o"), color="grey", label=RIGS[p].name) for p in m["plants"]]
    fig.legend(handles=handles, fontsize=8, loc="outside right center")
    ax.set_title("Does offline accuracy predict closed-loop value?\n(dotted: PD alone)")
    return fig


def nrmse_rows(m: dict) -> tuple[list, list]:
    """Test and OOD NRMSE (mean ± half the 95 % interval) of every learner, plant and size."""
    rows = []
    for p in m["plants"]:
        for lr in m["learners"]:
            for n in m["sample_sizes"]:
                cells = []
                for part in ("test", "ood"):
                    q = quantity(m["nrmse"][p][lr][str(n)][part])
                    cells.append(f"{q.mean:.3g} ± {(q.hi - q.lo) / 2:.2g}")
                ep = m["epochs"][p][lr][str(n)]
                rows.append((p, TITLES[lr], f"{n:,}", *cells, "—" if not any(ep) else f"{min(ep):.0f}-{max(ep):.0f}"))
        rows.append((p, TITLES["exact"], "—", f"{m['exact'][p]['test']:.3g}", f"{m['exact'][p]['ood']:.3g}", "—"))
    return ["plant", "learner", "samples", "test NRMSE", "OOD NRMSE", "epochs (seeds' range)"], rows


def tracking_rows(m: dict) -> tuple[list, list]:
    """Tracking RMSE (mrad) on the test reference: PD alone, PD + exact, PD + each learner."""
    rows = []
    for p in m["plants"]:
        t = m["tracking"][p]
        rows.append((p, "PD alone", f"{t['pd'] * 1e3:.3g}", "1"))
        rows.append((p, "PD + exact model", f"{t['exact'] * 1e3:.3g}", f"{t['exact'] / t['pd']:.3g}"))
        for lr in m["learners"]:
            q = quantity(t[lr])
            rows.append((p, f"PD + {TITLES[lr]}", f"{q.mean * 1e3:.3g} ± {(q.hi - q.lo) / 2 * 1e3:.2g}",
                         f"{q.mean / t['pd']:.3g}"))
    return ["plant", "controller", "tracking RMSE (mrad)", "ratio to PD alone"], rows


def cost_rows(timings: dict) -> tuple[list, list]:
    """Training time of a cell (all its seeds) and prediction time per 1,000 samples (wall clock, this run)."""
    rows = [(k.split("/")[0], TITLES[k.split("/")[1]], f"{v['train_s']:.1f}", f"{v['predict_s_per_1000'] * 1e3:.2f}")
            for k, v in timings.items()]
    return ["plant", "learner", "training s (all seeds)", "prediction ms / 1,000 samples"], rows
