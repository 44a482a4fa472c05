"""The training loops every study uses for torch models, plus seeding and data splits.

Two loops share one :class:`TrainConfig`, one seeding scheme, the lr schedule, the validation split
and best-epoch restore with early stopping:

- :func:`train` (and :func:`train_seeds`): one supervised network and one optimiser, a loss of
  (prediction, target): MLPs, LSTMs, DeLaN, seeds trained one after another or batched, on torch
  or (plain MLPs) on the compiled epoch of :mod:`studylib.mlp_kernel`;
- :func:`studylib.adversarial.train_adversarial`, in its own module: several networks and several
  optimisers taking turns on every mini-batch, for the GANs of study 05 (:mod:`studylib.learners.gan`).

A study builds its own ``nn.Module`` (initialisation is the caller's business), describes the
optimisation with a :class:`TrainConfig` and calls :func:`train`, which returns a :class:`History`.
:func:`train` is deterministic: the same initial weights and the same config give bit-identical
weights and losses (on the same machine and torch build).

Example::

    set_seed(0)
    model = nn.Sequential(nn.Linear(6, 64), nn.ReLU(), nn.Linear(64, 3))
    hist = train(model, X, y, TrainConfig(epochs=200, lr_schedule=((0, 1e-3), (100, 1e-4))))
    hist.best_epoch, hist.best_val_loss
"""

from __future__ import annotations

import math
import random
import warnings
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import numpy as np
import torch
from torch import nn
from .progress import tqdm
from .seeds import check_seeds

__all__ = ["set_seed", "reproducible", "TrainConfig", "History", "train", "split_indices", "train_seeds"]


def set_seed(seed: int) -> None:
    """Seed python's ``random``, numpy's global generator and torch's global generator.

    Studies that need independent streams should still pass explicit generators; this only fixes
    the global state (e.g. before building a model so its initial weights are reproducible).
    """
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be a non-negative int, got {seed!r}")
    seed = int(seed)
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def reproducible(seed: int, threads: int = 1) -> None:
    """What a study notebook calls once, after its parameters: torch on ``threads`` threads (one by
    default, so reductions keep their order) and every global generator seeded (:func:`set_seed`),
    so a rerun with the same parameters gives bit-identical numbers."""
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads must be a positive int, got {threads!r}")
    torch.set_num_threads(threads)
    set_seed(seed)


# ----------------------------------------------------------------------------- config / history


@dataclass
class TrainConfig:
    """How :func:`train` optimises a model.

    Parameters
    ----------
    epochs : int
        Maximum number of passes over the training set.
    batch_size : int
        Mini-batch size (the last batch of an epoch may be smaller).
    lr : float
        Adam learning rate, used until the first ``lr_schedule`` entry applies.
    lr_schedule : tuple of (epoch, lr) pairs
        Piecewise-constant schedule: from ``epoch`` (0-based) on, use ``lr``.  Epochs must be
        strictly increasing.  ``()`` means a constant ``lr``.  Example: ``((0, 1e-3), (100, 1e-4))``.
    weight_decay : float
        Adam's L2 penalty (``torch.optim.Adam(weight_decay=...)``, i.e. added to the gradient,
        not decoupled AdamW).
    val_fraction : float
        Fraction of the training data held out for validation when no explicit validation set
        is given, in ``[0, 1)``.  ``0`` validates on the training data itself.
    patience : int or None
        ``None``: run all epochs (the best-validation weights are still restored at the end).
        An int: stop after that many consecutive epochs without a new best validation loss.
    seed : int
        Seeds the mini-batch shuffling, the validation split and torch's RNG inside ``train``
        (e.g. dropout).  It does not initialise the model.
    progress : bool
        Show a tqdm progress bar over epochs.
    desc : str
        Progress-bar label.
    backend : {"torch", "numba"}
        ``"torch"``: torch's autograd and Adam, any model. ``"numba"``: the compiled epoch of
        :mod:`studylib.mlp_kernel` for a plain MLP (an ``nn.Sequential`` of Linear layers with one
        ReLU, Tanh, LeakyReLU, Sigmoid or Softplus between them, or a seed-batched ``SeedBatchedMLP``) on mean squared
        or mean absolute error, without weight decay; everything else of :func:`train` (data,
        shuffling, schedule, early stopping, best-epoch restore) is the same code, and the
        validation loss is computed by the kernel too (the same mean, to float rounding). The same
        updates to float rounding, 5-100x faster at batch 32 (``benchmarks/bench_mlp_kernel.py``).
        Other models or losses raise ValueError.
    fused_adam : bool
        Adam's fused kernel (``torch.optim.Adam(fused=True)``) instead of its multi-tensor one
        (``foreach=True``, the default).  The same update to float rounding (not bit for bit), and
        faster where per-step overhead dominates: 24 % off a 2 × 8 MLP step and 6-10 % off a
        10-seed DeLaN step at batch 32 (``benchmarks/bench_delan.py``).  Off by default so the
        studies that do not ask for it keep their numbers bit for bit.
    """

    epochs: int = 1000
    batch_size: int = 32
    lr: float = 1e-3
    lr_schedule: tuple = ()
    weight_decay: float = 0.0
    val_fraction: float = 0.15
    patience: int | None = None
    seed: int = 0
    progress: bool = True
    desc: str = "train"
    backend: str = "torch"
    fused_adam: bool = False

    def __post_init__(self):
        _require_int("epochs", self.epochs, minimum=1)
        _require_int("batch_size", self.batch_size, minimum=1)
        _require_int("seed", self.seed, minimum=0)
        if self.patience is not None:
            _require_int("patience", self.patience, minimum=1)
        if not (self.lr > 0 and math.isfinite(self.lr)):
            raise ValueError(f"TrainConfig.lr must be a positive finite number, got {self.lr!r}")
        if not self.weight_decay >= 0:
            raise ValueError(f"TrainConfig.weight_decay must be >= 0, got {self.weight_decay!r}")
        if not 0 <= self.val_fraction < 1:
            raise ValueError(f"TrainConfig.val_fraction must be in [0, 1), got {self.val_fraction!r}")
        self.lr_schedule = _check_schedule(self.lr_schedule)
        if self.backend not in ("torch", "numba"):
            raise ValueError(f"TrainConfig.backend must be 'torch' or 'numba', got {self.backend!r}")
        if not isinstance(self.fused_adam, bool):
            raise ValueError(f"TrainConfig.fused_adam must be True or False, got {self.fused_adam!r}")

    def lr_at(self, epoch: int) -> float:
        """Learning rate in effect during ``epoch`` (0-based)."""
        lr = self.lr
        for start, value in self.lr_schedule:
            if epoch >= start:
                lr = value
        return lr


def _require_int(name: str, value, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"TrainConfig.{name} must be an int >= {minimum}, got {value!r}")


def _check_schedule(schedule) -> tuple[tuple[int, float], ...]:
    """Validate an lr schedule and return it as a tuple of ``(int, float)`` pairs."""
    pairs = []
    for entry in schedule:
        if len(entry) != 2:
            raise ValueError(f"TrainConfig.lr_schedule entries must be (epoch, lr) pairs, got {entry!r}")
        epoch, lr = entry
        if isinstance(epoch, bool) or not isinstance(epoch, (int, np.integer)) or epoch < 0:
            raise ValueError(f"TrainConfig.lr_schedule epoch must be an int >= 0, got {epoch!r}")
        if not (lr > 0 and math.isfinite(lr)):
            raise ValueError(f"TrainConfig.lr_schedule lr must be positive and finite, got {lr!r}")
        pairs.append((int(epoch), float(lr)))
    epochs = [e for e, _ in pairs]
    if any(b <= a for a, b in zip(epochs, epochs[1:])):
        raise ValueError(f"TrainConfig.lr_schedule epochs must be strictly increasing, got {epochs}")
    return tuple(pairs)


@dataclass
class History:
    """What happened during :func:`train`; every list has one entry per epoch run.

    ``best_epoch`` is 0-based (``-1`` if no finite validation loss was ever seen), and
    ``best_val_loss`` is the validation loss of the weights left in the model.  Seeds trained
    together (``train(..., seeds=...)``) get one History each; a seed stopped early has its lists
    end at its own last epoch.
    """

    train_loss: list[float] = field(default_factory=list)
    val_loss: list[float] = field(default_factory=list)
    best_epoch: int = -1
    best_val_loss: float = math.inf
    epochs_run: int = 0
    lr: list[float] = field(default_factory=list)
    stopped_early: bool = False


# ----------------------------------------------------------------------------- splits


def split_indices(n: int, fractions: Sequence[float] = (0.7, 0.15, 0.15), seed: int = 0) -> tuple[np.ndarray, ...]:
    """Randomly partition ``range(n)`` into parts of the given fractions.

    Parameters
    ----------
    n : int
        Number of samples.
    fractions : sequence of float
        Non-negative fractions summing to 1, one per part.  Part sizes are
        ``round(cumsum(fractions) * n)`` differences, so they always add up to ``n``.
    seed : int
        Seed of the permutation (``numpy.random.default_rng``).

    Returns
    -------
    tuple of ndarray
        One sorted int array per fraction; together they hold every index exactly once.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n must be a non-negative int, got {n!r}")
    fr = np.asarray(fractions, dtype=float)
    if fr.ndim != 1 or fr.size == 0:
        raise ValueError(f"fractions must be a non-empty 1-D sequence, got {fractions!r}")
    if np.any(fr < 0) or not np.isclose(fr.sum(), 1.0):
        raise ValueError(f"fractions must be non-negative and sum to 1, got {tuple(fr)} (sum {fr.sum():g})")
    bounds = np.round(np.cumsum(fr) * n).astype(int)
    bounds[-1] = n
    perm = np.random.default_rng(seed).permutation(n)
    parts = np.split(perm, bounds[:-1])
    return tuple(np.sort(p) for p in parts)


# ----------------------------------------------------------------------------- training


def _as_tensor(a, name: str, device) -> torch.Tensor:
    if isinstance(a, torch.Tensor):
        t = a.detach()
    else:
        t = torch.as_tensor(np.asarray(a))
    if t.ndim == 0:
        raise ValueError(f"{name} must have a sample axis, got a scalar")
    return t.to(device=device, dtype=torch.float32)


def _prepare_data(X, y, X_val, y_val, config: TrainConfig, device):
    """Tensors for training and validation, splitting off ``config.val_fraction`` if needed."""
    X, y = _as_tensor(X, "X", device), _as_tensor(y, "y", device)
    if X.shape[0] != y.shape[0]:
        raise ValueError(f"X has {X.shape[0]} samples but y has {y.shape[0]}")
    if X.shape[0] == 0:
        raise ValueError("X is empty")
    if (X_val is None) != (y_val is None):
        raise ValueError("give both X_val and y_val, or neither")
    if X_val is not None:
        X_val, y_val = _as_tensor(X_val, "X_val", device), _as_tensor(y_val, "y_val", device)
        if X_val.shape[0] != y_val.shape[0]:
            raise ValueError(f"X_val has {X_val.shape[0]} samples but y_val has {y_val.shape[0]}")
        if X_val.shape[0] == 0:
            raise ValueError("X_val is empty")
        return X, y, X_val, y_val
    if config.val_fraction == 0:
        return X, y, X, y
    fit_idx, val_idx = split_indices(X.shape[0], (1 - config.val_fraction, config.val_fraction), config.seed)
    if len(fit_idx) == 0 or len(val_idx) == 0:
        raise ValueError(
            f"val_fraction={config.val_fraction} leaves an empty train or validation part "
            f"of {X.shape[0]} samples; pass X_val/y_val explicitly")
    fit_idx, val_idx = torch.as_tensor(fit_idx, device=device), torch.as_tensor(val_idx, device=device)
    return X[fit_idx], y[fit_idx], X[val_idx], y[val_idx]


def _check_shapes(pred: torch.Tensor, target: torch.Tensor) -> None:
    if pred.shape != target.shape:
        raise ValueError(
            f"model output shape {tuple(pred.shape)} does not match target shape {tuple(target.shape)}; "
            "reshape y (e.g. y.reshape(-1, 1) for a 1-output model) or pass a loss_fn that handles it")


def _run_epoch(model, opt, X, y, loss_fn, batch_size: int, gen: torch.Generator) -> float:
    """One shuffled pass; returns the sample-weighted mean of the mini-batch losses."""
    model.train()
    n = X.shape[0]
    perm = torch.randperm(n, generator=gen).to(X.device)
    total = 0.0
    for start in range(0, n, batch_size):
        idx = perm[start:start + batch_size]
        opt.zero_grad(set_to_none=True)
        loss = loss_fn(model(X[idx]), y[idx])
        loss.backward()
        opt.step()
        total += loss.item() * len(idx)
    return total / n


def _per_seed_loss(loss_fn, pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Losses of a seed-batched prediction, shape (S,): ``loss_fn`` on each seed's (B, ...) slice,
    or the mean squared error of each slice when ``loss_fn`` is ``None`` (one vectorised op)."""
    if loss_fn is None:
        return (pred - target).square().flatten(1).mean(dim=1)
    return torch.stack([loss_fn(pred[s], target[s]) for s in range(pred.shape[0])])


def _run_epoch_seeds(model, opt, X, y, loss_fn, batch_size: int, gens: Sequence[torch.Generator]) -> list[float]:
    """One pass of a seed-batched model: seed ``s`` walks its own permutation (drawn from
    ``gens[s]``, the draw a one-seed run would make), the per-seed losses are summed for one
    backward pass.  ``X``, ``y`` are (S, N, ...).  Returns each seed's sample-weighted mean loss."""
    model.train()
    n_seeds, n = X.shape[0], X.shape[1]
    perms = torch.stack([torch.randperm(n, generator=g) for g in gens]).to(X.device)
    rows = torch.arange(n_seeds, device=X.device)[:, None]
    total = [0.0] * n_seeds
    for start in range(0, n, batch_size):
        idx = perms[:, start:start + batch_size]
        opt.zero_grad(set_to_none=True)
        losses = _per_seed_loss(loss_fn, model(X[rows, idx]), y[rows, idx])
        losses.sum().backward()
        opt.step()
        for s, value in enumerate(losses.detach().tolist()):  # as a one-seed run sums them
            total[s] += value * idx.shape[1]
    return [t / n for t in total]


@torch.no_grad()
def _evaluate(model, X, y, loss_fn, seeds: bool = False) -> float | list[float]:
    """Loss on the whole set (``seeds``: per-seed losses of a seed-batched model, as a list)."""
    model.eval()
    if seeds:
        loss = _per_seed_loss(loss_fn, model(X), y).double().tolist()
    else:
        loss = loss_fn(model(X), y).item()
    model.train()
    return loss


def _snapshot(model: nn.Module, seed_index: int | None = None) -> dict[str, torch.Tensor]:
    """A copy of the weights: the whole ``state_dict``, or (``seed_index``) every parameter's
    slice ``[seed_index]`` of a seed-batched model."""
    if seed_index is None:
        return {k: v.detach().clone() for k, v in model.state_dict().items()}
    return {k: p.detach()[seed_index].clone() for k, p in model.named_parameters()}


@torch.no_grad()
def _restore_seed(model: nn.Module, seed_index: int, state: dict[str, torch.Tensor]) -> None:
    for k, p in model.named_parameters():
        p[seed_index].copy_(state[k])


def _check_seeds(seeds, params: list[torch.Tensor]) -> list[int]:
    seeds = list(check_seeds(seeds))
    for p in params:
        if p.ndim == 0 or p.shape[0] != len(seeds):
            raise ValueError(
                f"with {len(seeds)} seeds every parameter needs the seed axis first (size {len(seeds)}); "
                f"found a parameter of shape {tuple(p.shape)}")
    return [int(s) for s in seeds]


def _seed_data(X, y, X_val, y_val, config: TrainConfig, seeds: list[int], device):
    """(S, N, ...) training and validation tensors: seed ``s`` gets exactly the split a one-seed
    :func:`train` with ``config.seed = s`` would make (a shared one when ``X_val`` is given or
    ``val_fraction`` is 0); shared data are broadcast views, not copies."""
    parts = [_prepare_data(X, y, X_val, y_val, replace(config, seed=s), device)
             for s in (seeds if X_val is None and config.val_fraction > 0 else seeds[:1])]
    if len(parts) == 1:
        return tuple(t.unsqueeze(0).expand(len(seeds), *t.shape) for t in parts[0])
    return tuple(torch.stack(ts) for ts in zip(*parts))


def train(model: nn.Module, X, y, config: TrainConfig | None = None, X_val=None, y_val=None,
          loss_fn: Callable[[torch.Tensor, torch.Tensor], torch.Tensor] | None = None,
          seeds: Sequence[int] | None = None) -> History | list[History]:
    """Train ``model`` in place with Adam on mini-batches; restore its best-validation weights.

    Parameters
    ----------
    model : nn.Module
        Already initialised; its weights are updated in place.  With ``seeds``, a seed-batched
        model: it maps (S, B, ...) inputs to (S, B, ...) outputs, and every parameter carries the
        seed axis (size S) first, slice ``s`` belonging to seed ``seeds[s]`` alone.
    X : array or tensor, shape (N, ...)
        Inputs (converted to float32 on the model's device).
    y : array or tensor, shape (N, ...)
        Targets; with the default loss the model output must have exactly this shape
        (with ``seeds``: (S, N, ...)).
    config : TrainConfig, optional
        Defaults to ``TrainConfig()``.
    X_val, y_val : array or tensor, shape (M, ...), optional
        Explicit validation set.  Without it, ``config.val_fraction`` of ``X`` is held out
        (chosen with ``config.seed``; with ``seeds``, each seed's own), or the training data is
        used if that fraction is 0.
    loss_fn : callable, optional
        ``loss_fn(pred, target) -> scalar tensor``; default mean squared error.  With ``seeds``
        it is applied to each seed's (B, ...) slice (the default MSE in one vectorised op).
    seeds : sequence of int, optional
        Train S seeds together in one seed-batched model.  Seed ``s`` shuffles with its own
        generator (the permutation a one-seed run with ``config.seed = s`` draws), its own
        validation split, validation loss, best epoch, restored best weights and early stop
        (a stopped seed's history ends there and its best weights are put back at the end).  The
        per-seed losses are summed for one backward pass; Adam is elementwise, so each seed's
        update is its own.  Each step equals the one-seed run's step to float rounding (the
        batched matmul and ``nn.Linear`` may differ in the last bit) — except for random draws
        inside the model (dropout), for which torch is seeded with ``config.seed``.  Over a whole
        training the two can part for good where a loss is not smooth: with MAE a residual near 0
        that changes sign by rounding flips its gradient (measured in study 02: seed 0 of the
        174-100x4-1 MLP, bit-identical to epoch 22, stopped at 84 epochs batched and 197 alone;
        test accuracy 97.6 vs 97.9 %, within the spread between seeds).  Both runs are valid
        trainings of that seed; neither is the reference.

    Notes
    -----
    Adam runs its multi-tensor implementation (``foreach=True``; ``config.fused_adam`` asks for
    the fused one): the same numbers as torch's per-parameter loop (checked bit for bit on MLPs,
    an LSTM and with weight decay), and faster
    for nets of many small parameters (the per-parameter loop was ~30% of a DeLaN step).

    Returns
    -------
    History, or list of History (one per seed, in the order of ``seeds``)
        Per-epoch losses and learning rates, and the best epoch.  ``train_loss[e]`` is the mean of
        the mini-batch losses during epoch ``e``; ``val_loss[e]`` is the full validation loss after it.
    """
    config = TrainConfig() if config is None else config
    params = list(model.parameters())
    if not params:
        raise ValueError("model has no parameters to train")
    device = params[0].device
    batched = seeds is not None
    if batched:
        seeds = _check_seeds(seeds, params)
        X, y, X_val, y_val = _seed_data(X, y, X_val, y_val, config, seeds, device)
    else:
        seeds = [config.seed]
        X, y, X_val, y_val = _prepare_data(X, y, X_val, y_val, config, device)
    check_shapes = loss_fn is None
    if not batched:
        loss_fn = nn.functional.mse_loss if loss_fn is None else loss_fn
    kernel = _kernel(model, loss_fn, config, X, y, X_val, y_val, batched) if config.backend == "numba" else None
    if check_shapes:
        with torch.no_grad():
            model.eval()
            _check_shapes(model(X[:, :1] if batched else X[:1]), y[:, :1] if batched else y[:1])
            model.train()

    opt = None if kernel else torch.optim.Adam(params, lr=config.lr_at(0), weight_decay=config.weight_decay,
                                               **({"fused": True} if config.fused_adam else {"foreach": True}))
    gens = [torch.Generator().manual_seed(s) for s in seeds]
    n_seeds = len(seeds)
    hists = [History() for _ in seeds]
    best_states, since_best, active = [None] * n_seeds, [0] * n_seeds, [True] * n_seeds
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(config.seed)  # dropout etc. inside train, without touching the caller's RNG
        bar = tqdm(range(config.epochs), desc=config.desc, disable=not config.progress)
        for epoch in bar:
            lr = config.lr_at(epoch)
            if kernel is not None:  # the same permutations as torch's; the weights stay packed until the end
                runner, Xk, yk, Xvk, yvk = kernel
                train_losses = runner.epoch(Xk, yk, [torch.randperm(Xk.shape[1], generator=g).numpy() for g in gens],
                                            lr, config.batch_size)
                val_losses = runner.val_losses(Xvk, yvk)
            elif batched:
                for group in opt.param_groups:
                    group["lr"] = lr
                train_losses = _run_epoch_seeds(model, opt, X, y, loss_fn, config.batch_size, gens)
                val_losses = _evaluate(model, X_val, y_val, loss_fn, seeds=True)
            else:
                for group in opt.param_groups:
                    group["lr"] = lr
                train_losses = [_run_epoch(model, opt, X, y, loss_fn, config.batch_size, gens[0])]
                val_losses = [_evaluate(model, X_val, y_val, loss_fn)]
            for s, hist in enumerate(hists):
                if not active[s]:
                    continue
                hist.train_loss.append(train_losses[s])
                hist.val_loss.append(val_losses[s])
                hist.lr.append(lr)
                hist.epochs_run = epoch + 1
                if val_losses[s] < hist.best_val_loss:
                    hist.best_val_loss, hist.best_epoch, since_best[s] = val_losses[s], epoch, 0
                    best_states[s] = (kernel[0].snapshot(s) if kernel is not None
                                      else _snapshot(model, s if batched else None))
                else:
                    since_best[s] += 1
                if config.patience is not None and since_best[s] >= config.patience:
                    hist.stopped_early, active[s] = True, False
            bar.set_postfix(train=f"{min(train_losses):.4g}", val=f"{min(val_losses):.4g}", refresh=False)
            if not any(active):
                break
        bar.close()
    for s, state in enumerate(best_states):
        if state is None:
            warnings.warn(f"validation loss was never finite{f' for seed {seeds[s]}' if batched else ''}; "
                          "keeping the last weights", RuntimeWarning)
        elif kernel is not None:
            kernel[0].restore(s, state)
        elif batched:
            _restore_seed(model, s, state)
        else:
            model.load_state_dict(state)
    if kernel is not None:
        kernel[0].write_back()
    model.train()
    return hists if batched else hists[0]


def _kernel(model, loss_fn, config: TrainConfig, X, y, X_val, y_val, batched: bool):
    """The numba backend of :func:`train`: (the packed model, then X, y, X_val, y_val as
    (S, N, features) float32 arrays). Refuses what it cannot train the same as torch (ValueError)."""
    from .mlp_kernel import KernelMLP

    if config.weight_decay:
        raise ValueError("the numba backend has no weight decay; use backend='torch'")

    def arrays(a, b):
        an = a.detach().cpu().numpy() if batched else a.detach().cpu().numpy()[None]
        bn = b.detach().cpu().numpy() if batched else b.detach().cpu().numpy()[None]
        if an.ndim != 3:
            raise ValueError(f"the numba backend needs (N, features) inputs, got {tuple(a.shape)}")
        S, N = an.shape[:2]
        return np.ascontiguousarray(an, dtype=np.float32), np.ascontiguousarray(bn.reshape(S, N, -1), dtype=np.float32)

    runner = KernelMLP(model, loss_fn)
    return (runner, *arrays(X, y), *arrays(X_val, y_val))


def train_seeds(make_model: Callable[[int], nn.Module], X, y, config: TrainConfig, seeds: Sequence[int],
                **kw) -> list[tuple[nn.Module, History]]:
    """Train one fresh model per seed.

    For each seed: ``set_seed(seed)``, ``model = make_model(seed)``, then
    ``train(model, X, y, config with seed=seed, **kw)`` (``kw``: ``X_val``, ``y_val``, ``loss_fn``).

    Returns
    -------
    list of (model, History)
        In the order of ``seeds``.
    """
    results = []
    for seed in seeds:
        set_seed(seed)
        model = make_model(seed)
        cfg = replace(config, seed=int(seed), desc=f"{config.desc} seed={seed}")
        results.append((model, train(model, X, y, cfg, **kw)))
    return results
