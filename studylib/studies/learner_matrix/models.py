"""Study 06's learners and cells: one stopping rule for every learner, every cell on the executor.

A *cell* is (plant, learner, training samples): every seed of that learner trained on the same
subset of the plant's training pool, validated on the plant's validation run, and scored on its
test run (in distribution) and its out-of-distribution run. Learners (all shared ones, from
:mod:`studylib.learners`; nothing here re-implements one):

==================  =========================================================================
``mlp``             :class:`~studylib.learners.MLPRegressor`, ``layers`` × ``hidden`` tanh
``lstm``            :class:`~studylib.learners.LSTMRegressor` on the last ``history`` samples
                    (paper 02's learner, on short histories)
``lm``              :class:`~studylib.learners.LMMLPRegressor`, one tanh layer by
                    Levenberg-Marquardt (paper 04)
``rbf``             :class:`~studylib.learners.RBFRegressor`, Gaussian units on k-means
                    centres (paper 04)
``delan``           :class:`~studylib.learners.DeLaNRegressor` (paper 01: M(q) = L Lᵀ, V(q));
                    conservative, so it has no term for friction
``delan_friction``  :class:`~studylib.learners.delan_variants.FrictionDeLaNRegressor`: DeLaN
                    plus a learned viscous + Coulomb law per joint (paper 01's ref. 9)
``delan_fnn``       :class:`~studylib.learners.delan_variants.DeLaNFNNRegressor`: DeLaN and a
                    penalised FNN trained together (Liu et al., paper 01's ref. 7)
``residual``        paper 01's scheme: DeLaN first, then an MLP on each seed's residual
``gan``             :class:`~studylib.learners.gan.GANRegressor`, the conditional GAN that
                    paper 05 found best on inverse dynamics (its "GAN", eq. 8): generator and
                    discriminator of ``layers`` × ``hidden`` LeakyReLU(0.1) units (paper 05's
                    Table 3 activation), input noise σ = ``gan_sigma``, the paper's objective
                    (no supervised term)
``exact``           the plant's own model (``model_torque``): the reference, not trained
==================  =========================================================================

The seed-batched ones (``BATCHED``) train all seeds as one module through the one trainer; the
others one seed at a time.

The stopping rule, the same for every gradient-trained learner: Adam at ``lr``, mini-batches of
``batch_size``, at most ``max_epochs`` epochs, stopped when the validation loss has not improved
for ``patience`` epochs, the best-validation weights kept. Levenberg-Marquardt stops on the same
validation run after ``lm_max_fail`` failed epochs (MATLAB's ``max_fail`` rule, as paper 04); the
RBF network's output layer is solved in closed form (nothing to stop).

The error measure is the normalised RMSE: per joint the RMSE over the run divided by the standard
deviation of that joint's measured torque on the same run, averaged over the actuated joints (1 =
no better than predicting each joint's mean torque; a passive joint's torque is 0, never scored).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...cache import Cache, array_digest
from ...learners import DeLaNRegressor, LMMLPRegressor, LSTMRegressor, MLPRegressor, RBFRegressor
from ...learners.delan_variants import DeLaNFNNRegressor, FrictionDeLaNRegressor
from ...learners.gan import GANRegressor
from ...seeds import child_seed
from ...trainer import TrainConfig
from .data import KINDS, NAME, RIGS, arrays, histories, history_arrays, loop_reference, run_loop, run_specs, subset_indices

LEARNERS = ("mlp", "lstm", "lm", "rbf", "delan", "delan_friction", "delan_fnn", "residual", "gan")  # trained
ALL = (*LEARNERS, "exact")  # "exact": the plant's model
TITLES = {"mlp": "MLP", "lstm": "LSTM (short history)", "lm": "LM-trained MLP", "rbf": "RBF network",
          "delan": "DeLaN", "delan_friction": "DeLaN + friction", "delan_fnn": "DeLaN ∥ FNN (Liu et al.)",
          "residual": "DeLaN, then FNN on its residual", "gan": "GAN (study 05's CGAN)", "exact": "exact model"}
BATCHED = ("mlp", "delan", "delan_friction", "delan_fnn")  # seeds trained together in one module


def nrmse(pred: np.ndarray, y: np.ndarray) -> float:
    """Mean over joints of RMSE_j / std(y_j) (y's own spread on the same run)."""
    pred, y = np.asarray(pred, float), np.asarray(y, float)
    if pred.shape != y.shape or y.ndim != 2:
        raise ValueError(f"pred and y must be (N, n) of one shape, got {pred.shape} and {y.shape}")
    sd = y.std(0)
    if np.any(sd == 0):
        raise ValueError("a joint's torque is constant on this run: its NRMSE is undefined")
    return float(np.mean(np.sqrt(np.mean((pred - y) ** 2, axis=0)) / sd))


def train_config(P) -> TrainConfig:
    """The one stopping rule of the gradient-trained learners (module docstring)."""
    return TrainConfig(epochs=P.max_epochs, batch_size=P.batch_size, lr=P.lr, patience=P.patience,
                       val_fraction=0.0, progress=False)


def seeds_of(P, plant: str, learner: str) -> tuple[int, ...]:
    """The learner's seeds on a plant: ``n_seeds`` streams named by (plant, learner)."""
    return tuple(child_seed(P.seed, "init", plant, learner, k) % 2**31 for k in range(P.n_seeds))


def make_learner(P, learner: str, n: int, seed, scales: dict):
    """An unfitted learner of the protocol for an n-joint plant (``seed``: the tuple of seeds for
    the seed-batched learners, an int for the others). ``residual`` is built as its two parts by
    :func:`fit_learner`."""
    hidden = (P.hidden,) * P.layers
    delan = dict(n_dof=n, hidden=hidden, activation="tanh", seeds=seed, config=train_config(P),
                 mass_scale=scales.get("mass", 1.0), potential_scale=scales.get("potential", 1.0))
    if learner == "mlp":
        return MLPRegressor(hidden=hidden, activation="tanh", scale_y=True, config=train_config(P),
                            **({"seeds": seed} if isinstance(seed, tuple) else {"seed": seed}))
    if learner == "lstm":
        return LSTMRegressor(hidden=P.hidden, num_layers=1, scale_y=True, config=train_config(P), seed=seed)
    if learner == "lm":
        return LMMLPRegressor(hidden=P.lm_hidden, max_epochs=P.lm_max_epochs, max_fail=P.lm_max_fail, seed=seed)
    if learner == "rbf":
        return RBFRegressor(n_centers=P.rbf_centers, seed=seed)
    if learner == "delan":
        return DeLaNRegressor(**delan)
    if learner == "delan_friction":
        return FrictionDeLaNRegressor(**delan)
    if learner == "delan_fnn":
        return DeLaNFNNRegressor(**delan, fnn_hidden=hidden, penalty=P.fnn_penalty)
    if learner == "gan":  # study 05's best on inverse dynamics; its generator is the prediction
        return GANRegressor(kind="cgan", hidden_layers=P.layers, hidden=P.hidden, sigma=P.gan_sigma,
                            config=train_config(P), seed=seed)
    raise ValueError(f"unknown learner {learner!r}; accepted: {', '.join(LEARNERS)}")


def fit_learner(P, learner: str, n: int, seeds: tuple, train: dict, val: dict):
    """Fit every seed of ``learner`` on ``train`` (validated on ``val``; each a dict of ``X``, ``y``
    and, for the LSTM, ``seq``). Returns ``(predict, epochs)``: ``predict(part) -> (S, N, n)`` for a
    dict like them, and the epochs each seed trained (0 for the RBF network's closed form; for
    ``residual``, its DeLaN's plus its MLP's).

    ``residual`` (paper 01, section 3.4): DeLaN's seeds first, then one MLP a seed on that seed's
    residual y − DeLaN(X), validated on the same residual of the validation run; the prediction is
    the sum."""
    X, y = train["X"], train["y"]
    scales = delan_scales(X, y, n)
    if learner in BATCHED:
        model = make_learner(P, learner, n, seeds, scales).fit(X, y, val["X"], val["y"])
        return (lambda part: model.predict_all(part["X"])), [h.epochs_run for h in model.histories_]
    if learner == "residual":
        lnn = make_learner(P, "delan", n, seeds, scales).fit(X, y, val["X"], val["y"])
        base, base_val = lnn.predict_all(X), lnn.predict_all(val["X"])
        fnns = [make_learner(P, "mlp", n, s, scales).fit(X, y - base[k], val["X"], val["y"] - base_val[k])
                for k, s in enumerate(seeds)]
        epochs = [h.epochs_run + f.history_.epochs_run for h, f in zip(lnn.histories_, fnns)]
        return (lambda part: lnn.predict_all(part["X"]) + np.stack([f.predict(part["X"]) for f in fnns])), epochs
    key = "seq" if learner == "lstm" else "X"
    models = [make_learner(P, learner, n, s, scales).fit(train[key], y, val[key], val["y"]) for s in seeds]
    epochs = [0 if learner == "rbf" else m.history_.epochs_run for m in models]
    return (lambda part: np.stack([m.predict(part[key]) for m in models])), epochs


# relative cost of a cell a sample and joint (measured in the first default runs), to start the
# dearest cells first so that both workers stay busy to the end
_COST = {"rbf": 0.05, "mlp": 1, "gan": 1, "lm": 2, "lstm": 3, "delan": 4, "residual": 5, "delan_friction": 8,
         "delan_fnn": 8}


def delan_scales(X: np.ndarray, y: np.ndarray, n: int) -> dict:
    """DeLaN's fixed output scales from the training data alone (no plant knowledge): an inertia
    std(τ)/std(q̈) and a potential std(τ)·(half the q span), joint-averaged, so that the network's
    M q̈ and dV/dq start at the torques' size."""
    q, qdd = X[:, :n], X[:, 2 * n:]
    tau_sd = y.std(0).mean()
    return {"mass": float(tau_sd / max(qdd.std(0).mean(), 1e-12)),
            "potential": float(tau_sd * max((q.max(0) - q.min(0)).mean() / 2, 1e-12))}


@dataclass(frozen=True)
class Cell:
    plant: str
    learner: str
    samples: int


def cells(P) -> list[Cell]:
    return [Cell(p, lr, int(n)) for p in P.plants for lr in P.learners for n in P.sample_sizes]


def fit_cell(job: dict) -> dict:
    """Train one cell (every seed) and score it: per-seed NRMSE on the test and OOD runs, the
    feedforward each seed gives on the test run's reference, and the costs (wall clock)."""
    P, cell, data = job["P"], job["cell"], job["data"]
    n = RIGS[cell.plant].n
    train = data["train"]  # the cell's subset of the pool (:func:`_cell_data`)
    seeds = seeds_of(P, cell.plant, cell.learner)
    t0 = time.perf_counter()
    predict, epochs = fit_learner(P, cell.learner, n, seeds, train, data["val"])
    out = {"train_s": np.float64(time.perf_counter() - t0), "epochs": np.array(epochs, dtype=float)}
    for part in ("test", "ood"):
        t1 = time.perf_counter()
        pred = predict(data[part])
        if part == "test":
            out["predict_s_per_1000"] = np.float64((time.perf_counter() - t1) / len(pred[0]) * 1000)
        act = RIGS[cell.plant].active
        out[f"nrmse_{part}"] = np.array([nrmse(p[:, act], data[part]["y"][:, act]) for p in pred])
    out["feedforward"] = predict(data["reference"])
    return out


def job_data(runs: dict, P) -> dict[str, dict]:
    """Per plant and part (train, val, test, ood): ``X`` = [q, qd, qdd], ``y`` = tau and, when the
    LSTM is trained, ``seq`` (its histories); and ``reference``: the same for the test run's
    reference (the closed-loop feedforward's input)."""
    out = {}
    for plant in P.plants:
        r, d = runs[plant], {}
        for part in KINDS:
            X, y = arrays(r[part])
            d[part] = {"X": X, "y": y}
            if "lstm" in P.learners:
                d[part]["seq"] = history_arrays(r[part], P.history)
        t = r["test"][0]
        ref = np.hstack([t.extras["q_ref"], t.extras["qd_ref"], t.extras["qdd_ref"]])
        d["reference"] = {"X": ref, **({"seq": histories(ref, P.history)} if "lstm" in P.learners else {})}
        out[plant] = d
    return out


def _cell_data(d: dict, cell: Cell, seed: int) -> dict:
    """What a cell's task needs of its plant's data: its training subset of the pool
    (:func:`~.data.subset_indices`), the other parts whole, the histories only for the LSTM."""
    idx = subset_indices(len(d["train"]["X"]), cell.samples, seed)
    out = {part: {k: v for k, v in arrs.items() if k != "seq" or cell.learner == "lstm"} for part, arrs in d.items()}
    out["train"] = {k: v[idx] for k, v in out["train"].items()}
    return out


def fit_cells(P, runs: dict) -> dict[Cell, dict]:
    """Every cell of :func:`cells` through the cached map (stored cells loaded, the others trained
    on the executor and stored as each finishes: an interrupted run resumes)."""
    todo = cells(P)
    data = job_data(runs, P)
    keys = [{"cell": [c.plant, c.learner, c.samples], "protocol": protocol_key(P),
             "runs": array_digest([data[c.plant][part][k] for part in ("train", "val") for k in ("X", "y")])}
            for c in todo]
    # the largest first: the two cores stay busy to the end
    cost = [c.samples * _COST[c.learner] * RIGS[c.plant].n for c in todo]
    order = list(np.argsort(cost)[::-1])
    jobs = [{"P": P, "cell": todo[i], "data": _cell_data(data[todo[i].plant], todo[i], P.seed)} for i in order]
    done = Cache(P.data_dir or None).map(f"{NAME}/cells", [keys[i] for i in order], fit_cell, jobs, code=__name__,
                                         desc="cells" if P.progress else None)
    return {todo[i]: r for i, r in zip(order, done)}


def protocol_key(P) -> dict:
    """What a cell's training depends on besides its data and its (plant, learner, samples)."""
    names = ("seed", "n_seeds", "layers", "hidden", "lr", "batch_size", "max_epochs", "patience", "lm_hidden",
             "lm_max_epochs", "lm_max_fail", "rbf_centers", "history", "fnn_penalty", "gan_sigma")
    return {k: getattr(P, k) for k in names}


# -- the exact model, and the closed loop ----------------------------------------------------------
def exact_scores(P, runs: dict) -> dict[str, dict]:
    """Per plant: the reference model's NRMSE on the test and OOD runs and its test-run
    feedforward (:meth:`~.data.Rig.exact_torque`)."""
    out = {}
    for plant in P.plants:
        rig = RIGS[plant]
        model = rig.build()
        r = {}
        for part in ("test", "ood"):
            ds = runs[plant][part][0]
            r[f"nrmse_{part}"] = nrmse(rig.exact_torque(model, ds.q, ds.qd, ds.qdd)[:, rig.active], ds.tau[:, rig.active])
        t = runs[plant]["test"][0]
        r["feedforward"] = rig.exact_torque(model, t.extras["q_ref"], t.extras["qd_ref"], t.extras["qdd_ref"])
        out[plant] = r
    return out


def track_one(job: dict) -> dict:
    """One closed-loop run: PD at ``bandwidth`` plus ``feedforward`` (given at the logged samples of the
    test run, linearly interpolated to the plant's step) along the test run's closed-loop reference
    (:func:`~.data.loop_reference`, :func:`~.data.run_loop`)."""
    spec, ff = job["spec"], job["feedforward"]
    rig = RIGS[spec.plant]
    plant = rig.build()
    q_ref, qd_ref = loop_reference(spec, rig, plant)
    every = max(1, int(round(spec.record_dt / rig.dt)))
    ff_dense = None
    if ff is not None:  # given at the logged samples (steps 0, every, ...): linear in between
        steps, at = np.arange(len(q_ref)), np.arange(len(ff)) * every
        ff_dense = np.stack([np.interp(steps, at, ff[:, j]) for j in range(ff.shape[1])], axis=1)
    r = run_loop(rig, plant, q_ref, qd_ref, ff_dense, job["bandwidth"])
    return {"rmse": np.float64(r["rmse"]), "rmse_joint": np.sqrt(np.mean((r["q"] - q_ref) ** 2, axis=0))}


def closed_loop(P, runs: dict, fits: dict, exact: dict) -> dict[str, dict]:
    """Every inverse model of the matrix as feedforward to the same PD loop on its plant, along the
    test run's reference: PD alone, PD + the exact model, PD + each seed of each learner's cell of
    the largest sample size. Per plant: ``{"pd": rmse, "exact": rmse, learner: [rmse per seed]}``
    (rad, over every joint and step), through the cached map."""
    n = max(P.sample_sizes)
    specs = {s.plant: s for s in run_specs(P) if s.kind == "test"}
    items, labels = [], []
    for plant in P.plants:
        ffs = [("pd", None, None), ("exact", None, exact[plant]["feedforward"])]
        ffs += [(lr, k, fits[Cell(plant, lr, n)]["feedforward"][k]) for lr in P.learners for k in range(P.n_seeds)]
        for label, k, ff in ffs:
            items.append({"spec": specs[plant], "feedforward": ff, "bandwidth": P.track_bandwidth})
            labels.append((plant, label, k))
    keys = [{"spec": [it["spec"].plant, it["spec"].seed, it["spec"].wavelength, it["spec"].duration,
                      it["spec"].amplitude, it["spec"].record_dt],
             "bandwidth": it["bandwidth"], "ff": "none" if it["feedforward"] is None else array_digest(it["feedforward"])}
            for it in items]
    done = Cache(P.data_dir or None).map(f"{NAME}/tracking", keys, track_one, items, code=__name__,
                                         desc="closed-loop runs" if P.progress else None)
    out: dict = {p: {} for p in P.plants}
    for (plant, label, k), r in zip(labels, done):
        if k is None:
            out[plant][label] = float(r["rmse"])
        else:
            out[plant].setdefault(label, []).append(float(r["rmse"]))
    return out


def collect_metrics(P, runs: dict, fits: dict, exact: dict, loop: dict) -> dict:
    """The numbers results.json keeps (every one reproduced by a rerun; costs go to timings)."""
    m = {"plants": list(P.plants), "learners": list(P.learners), "sample_sizes": list(P.sample_sizes),
         "n_seeds": P.n_seeds, "nrmse": {}, "epochs": {}, "exact": {}, "tracking": loop,
         "data": {p: {"train_samples": int(len(arrays(runs[p]["train"])[0])),
                      "collection_tracking_rmse": float(np.mean([d.meta["tracking_rmse_rad"]
                                                                 for k in runs[p] for d in runs[p][k]]))}
                  for p in P.plants}}
    for p in P.plants:
        m["exact"][p] = {part: float(exact[p][f"nrmse_{part}"]) for part in ("test", "ood")}
        m["nrmse"][p], m["epochs"][p] = {}, {}
        for lr in P.learners:
            m["nrmse"][p][lr] = {str(n): {part: fits[Cell(p, lr, n)][f"nrmse_{part}"].tolist() for part in ("test", "ood")}
                                 for n in P.sample_sizes}
            m["epochs"][p][lr] = {str(n): fits[Cell(p, lr, n)]["epochs"].tolist() for n in P.sample_sizes}
    return m


def cost_timings(P, fits: dict) -> dict:
    """Wall-clock costs per learner (timings, not metrics): training s per cell and prediction
    s per 1,000 samples, by plant at the largest sample size."""
    n = max(P.sample_sizes)
    return {f"{p}/{lr}": {"train_s": float(fits[Cell(p, lr, n)]["train_s"]),
                          "predict_s_per_1000": float(fits[Cell(p, lr, n)]["predict_s_per_1000"])}
            for p in P.plants for lr in P.learners}


def metric_numbers(m: dict) -> dict:
    """The part of :func:`collect_metrics` that results.json's ``metrics`` holds: numbers only (the
    plant and learner names are the keys of its tables, and the run's parameters)."""
    return {k: v for k, v in m.items() if k not in ("plants", "learners")}


def capped_cells(P, fits: dict) -> list[str]:
    """The cells where a seed trained to the epoch cap instead of stopping early (the stopping rule
    then did not decide; the notebook names them)."""
    out = []
    for c, r in fits.items():
        if c.learner in BATCHED or c.learner in ("lstm", "residual", "gan"):
            cap = P.max_epochs * (2 if c.learner == "residual" else 1)
            if np.any(np.asarray(r["epochs"]) >= cap):
                out.append(f"{c.plant}/{c.learner}/{c.samples}")
    return out
