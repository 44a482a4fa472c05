"""The adversarial training loop of the GANs (study 05, :mod:`studylib.learners.gan`): several
networks and several optimisers taking turns on every mini-batch (:class:`AdversarialStep`:
discriminator step(s), then generator step(s)), with a validation function of the caller's choosing.

It shares :mod:`studylib.trainer`'s :class:`~studylib.trainer.TrainConfig` (epochs, batches, the lr
schedule, the validation split, patience, seed), its data preparation and its seeding, so that the
supervised loop (:func:`studylib.trainer.train`) and this one make the same choices the same way.
It lives in its own module so that the supervised studies' stored trainings, keyed on the code
they run, do not follow changes to the GANs' loop.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import torch
from torch import nn

from .progress import tqdm
from .trainer import TrainConfig, _prepare_data, _snapshot

__all__ = ["AdversarialStep", "AdversarialHistory", "train_adversarial"]


@dataclass(frozen=True)
class AdversarialStep:
    """One optimiser's update inside each mini-batch of :func:`train_adversarial`.

    Parameters
    ----------
    name : str
        Label of the step (e.g. ``"d"`` for a discriminator, ``"g"`` for a generator); the key of
        its losses in :attr:`AdversarialHistory.losses`.  Unique among the steps.
    nets : tuple of str
        Keys of ``nets`` whose parameters this step's own Adam optimiser updates.  Every other
        net is frozen (``requires_grad=False``) for the duration of the step, so no gradient is
        computed for it (a generator step back-propagates through the discriminator's input only).
    loss : callable
        ``loss(X_batch, y_batch)`` returning a scalar tensor (minimised), or a dict of named
        scalar tensors whose sum is minimised (each term is then also logged, as
        ``"{name}.{key}"``).  Random draws inside it (input noise) should use torch's global
        generator, which :func:`train_adversarial` seeds with ``config.seed`` (and restores after).
    repeats : int
        Optimiser steps on each mini-batch (e.g. several critic steps per generator step); every
        repeat calls ``loss`` again, so noise is drawn afresh.
    lr_scale : float
        This optimiser's learning rate is ``lr_scale * config.lr_at(epoch)``, so the schedule
        applies to every optimiser alike (``lr_scale = lr_d / lr`` gives a discriminator its own rate).
    betas : (float, float)
        Adam's ``betas``.
    clip : float, optional
        After every update, clamp this step's parameters to ``[-clip, clip]`` (the weight
        clipping of a Wasserstein critic).  ``None``: no clipping.
    """

    name: str
    nets: tuple
    loss: Callable
    repeats: int = 1
    lr_scale: float = 1.0
    betas: tuple = (0.9, 0.999)
    clip: float | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"AdversarialStep.name must be a non-empty str, got {self.name!r}")
        nets = (self.nets,) if isinstance(self.nets, str) else tuple(self.nets)
        if not nets or not all(isinstance(n, str) for n in nets):
            raise ValueError(f"AdversarialStep.nets must name at least one net, got {self.nets!r}")
        object.__setattr__(self, "nets", nets)
        if not callable(self.loss):
            raise ValueError(f"AdversarialStep.loss must be callable, got {self.loss!r}")
        if isinstance(self.repeats, bool) or not isinstance(self.repeats, (int, np.integer)) or self.repeats < 1:
            raise ValueError(f"AdversarialStep.repeats must be an int >= 1, got {self.repeats!r}")
        if not (self.lr_scale > 0 and math.isfinite(self.lr_scale)):
            raise ValueError(f"AdversarialStep.lr_scale must be positive and finite, got {self.lr_scale!r}")
        if len(self.betas) != 2 or not all(0 <= b < 1 for b in self.betas):
            raise ValueError(f"AdversarialStep.betas must be two numbers in [0, 1), got {self.betas!r}")
        if self.clip is not None and not (self.clip > 0 and math.isfinite(self.clip)):
            raise ValueError(f"AdversarialStep.clip must be None or positive, got {self.clip!r}")


@dataclass
class AdversarialHistory:
    """What happened during :func:`train_adversarial`; every list has one entry per epoch run.

    ``losses[step]`` is the epoch's sample-weighted mean of that step's minimised loss (averaged
    over its repeats); a step whose loss returns a dict also gets ``losses["step.term"]`` for each
    term.  ``val_loss`` is the monitored validation loss (``val_fn``'s float, or its ``"loss"``
    entry), ``val_metrics`` every entry ``val_fn`` returned.  ``best_epoch`` is 0-based (``-1``
    if no finite validation loss was seen); ``best_val_loss`` is the validation loss of the
    weights left in the restored nets.  ``lr`` is ``config.lr_at(epoch)`` (each optimiser ran at
    its ``lr_scale`` times this).
    """

    losses: dict[str, list[float]] = field(default_factory=dict)
    val_loss: list[float] = field(default_factory=list)
    val_metrics: dict[str, list[float]] = field(default_factory=dict)
    best_epoch: int = -1
    best_val_loss: float = math.inf
    epochs_run: int = 0
    lr: list[float] = field(default_factory=list)
    stopped_early: bool = False


def _step_terms(out, step_name: str) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """The loss to minimise and the terms to log, from what a step's loss returned."""
    if isinstance(out, torch.Tensor):
        if out.ndim != 0:
            raise ValueError(f"step {step_name!r}: loss must be a scalar tensor, got shape {tuple(out.shape)}")
        return out, {}
    if isinstance(out, dict) and out:
        terms = dict(out)
        for key, value in terms.items():
            if not isinstance(value, torch.Tensor) or value.ndim != 0:
                raise ValueError(f"step {step_name!r}: loss term {key!r} must be a scalar tensor")
        return sum(terms.values()), terms
    raise ValueError(f"step {step_name!r}: loss must return a scalar tensor or a non-empty dict of them, "
                     f"got {type(out).__name__}")


def _unique_params(modules) -> list[nn.Parameter]:
    seen, params = set(), []
    for module in modules:
        for p in module.parameters():
            if id(p) not in seen:
                seen.add(id(p))
                params.append(p)
    return params


def _val_result(out) -> tuple[float, dict[str, float]]:
    if isinstance(out, dict):
        if "loss" not in out:
            raise ValueError(f"val_fn returned a dict without a 'loss' entry (keys: {', '.join(out)})")
        metrics = {k: float(v) for k, v in out.items()}
        return metrics["loss"], metrics
    value = float(out)
    return value, {"loss": value}


def train_adversarial(nets: dict[str, nn.Module], steps: Sequence[AdversarialStep], X, y,
                      val_fn: Callable, config: TrainConfig | None = None, X_val=None, y_val=None,
                      restore: Sequence[str] | None = None) -> AdversarialHistory:
    """Train several networks in place by alternating optimisers (GANs); restore the best epoch.

    Each epoch shuffles the training pairs once; for every mini-batch ``(X_b, y_b)`` the
    ``steps`` run in order (e.g. discriminator, then generator), each ``repeats`` times: zero its
    optimiser's gradients, ``step.loss(X_b, y_b).backward()`` with every net outside ``step.nets``
    frozen, one Adam update, optional weight clipping.  After each epoch ``val_fn(X_val, y_val)``
    is evaluated (nets in eval mode, no gradient); the weights of the ``restore`` nets at the
    epoch of lowest validation loss are put back at the end, and ``config.patience`` stops
    training after that many epochs without a new best.

    Shared with :func:`train`: :class:`TrainConfig` (``epochs``, ``batch_size``, ``lr`` and
    ``lr_schedule``, applied to every optimiser through ``lr_scale * config.lr_at(epoch)``;
    ``weight_decay``; ``val_fraction``; ``patience``; ``seed``; ``progress``/``desc``), the
    validation split, and the seeding: one ``torch.Generator`` seeded with ``config.seed`` draws
    the shuffles, and torch's global generator is seeded with ``config.seed`` inside
    ``torch.random.fork_rng`` (so the losses' noise is reproducible and the caller's RNG state
    is untouched).  The same initial weights and config give bit-identical weights.

    Parameters
    ----------
    nets : dict of str to nn.Module
        Every network taking part (already initialised), e.g. ``{"g": G, "d": D}``.
    steps : sequence of AdversarialStep
        The updates made on every mini-batch, in order.
    X, y : array or tensor, shape (N, ...)
        Training pairs (converted to float32 on the nets' device); the losses get mini-batches.
    val_fn : callable
        ``val_fn(X_val, y_val)`` returning the validation loss to minimise (a float or 0-d
        tensor), or a dict of floats holding it under ``"loss"`` with other metrics to record.
    config : TrainConfig, optional
        Defaults to ``TrainConfig()``.
    X_val, y_val : array or tensor, shape (M, ...), optional
        Explicit validation set; without it ``config.val_fraction`` of ``X`` is held out as in
        :func:`train`.
    restore : sequence of str, optional
        Nets whose best-epoch weights are restored (default: all of them, so the nets stay a
        consistent set).

    Returns
    -------
    AdversarialHistory
    """
    config = TrainConfig() if config is None else config
    if not isinstance(nets, dict) or not nets:
        raise ValueError("nets must be a non-empty dict of name -> nn.Module")
    for name, net in nets.items():
        if not isinstance(net, nn.Module):
            raise ValueError(f"nets[{name!r}] is not an nn.Module")
    steps = list(steps)
    if not steps or not all(isinstance(s, AdversarialStep) for s in steps):
        raise ValueError("steps must be a non-empty sequence of AdversarialStep")
    names = [s.name for s in steps]
    if len(set(names)) != len(names):
        raise ValueError(f"step names must be unique, got {names}")
    for s in steps:
        unknown = [n for n in s.nets if n not in nets]
        if unknown:
            raise ValueError(f"step {s.name!r} names unknown nets {unknown}; nets are {list(nets)}")
    restore = list(nets) if restore is None else list(restore)
    unknown = [n for n in restore if n not in nets]
    if unknown:
        raise ValueError(f"restore names unknown nets {unknown}; nets are {list(nets)}")
    if not callable(val_fn):
        raise ValueError("val_fn must be callable")

    all_params = _unique_params(nets.values())
    if not all_params:
        raise ValueError("the nets have no parameters to train")
    device = all_params[0].device
    X, y, X_val, y_val = _prepare_data(X, y, X_val, y_val, config, device)

    step_params = {}
    for s in steps:
        step_params[s.name] = _unique_params(nets[n] for n in s.nets)
        if not step_params[s.name]:
            raise ValueError(f"step {s.name!r}: its nets have no parameters")
    # fused Adam: the same update in one kernel per step (about 17% off a 5 x 256 GAN epoch here)
    opts = {s.name: torch.optim.Adam(step_params[s.name], lr=s.lr_scale * config.lr_at(0), betas=tuple(s.betas),
                                     weight_decay=config.weight_decay, fused=True) for s in steps}
    trainable = [p.requires_grad for p in all_params]
    gen = torch.Generator().manual_seed(config.seed)
    hist, best, since_best = AdversarialHistory(), None, 0
    n, bs = X.shape[0], config.batch_size
    try:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(config.seed)
            bar = tqdm(range(config.epochs), desc=config.desc, disable=not config.progress)
            for epoch in bar:
                lr = config.lr_at(epoch)
                for s in steps:
                    for group in opts[s.name].param_groups:
                        group["lr"] = s.lr_scale * lr
                for net in nets.values():
                    net.train()
                sums: dict[str, float] = {}
                perm = torch.randperm(n, generator=gen).to(device)
                for start in range(0, n, bs):
                    idx = perm[start:start + bs]
                    xb, yb = X[idx], y[idx]
                    weight = len(idx) / n
                    for s in steps:
                        own = {id(p) for p in step_params[s.name]}
                        for p, flag in zip(all_params, trainable):
                            p.requires_grad_(flag and id(p) in own)
                        opt = opts[s.name]
                        for _ in range(s.repeats):
                            opt.zero_grad(set_to_none=True)
                            total, terms = _step_terms(s.loss(xb, yb), s.name)
                            total.backward()
                            opt.step()
                            if s.clip is not None:
                                with torch.no_grad():
                                    for p in step_params[s.name]:
                                        p.clamp_(-s.clip, s.clip)
                            w = weight / s.repeats
                            sums[s.name] = sums.get(s.name, 0.0) + total.item() * w
                            for key, value in terms.items():
                                k = f"{s.name}.{key}"
                                sums[k] = sums.get(k, 0.0) + value.item() * w
                for p, flag in zip(all_params, trainable):
                    p.requires_grad_(flag)
                for net in nets.values():
                    net.eval()
                with torch.no_grad():
                    val_loss, metrics = _val_result(val_fn(X_val, y_val))
                for net in nets.values():
                    net.train()
                for key, value in sums.items():
                    hist.losses.setdefault(key, []).append(value)
                for key, value in metrics.items():
                    hist.val_metrics.setdefault(key, []).append(value)
                hist.val_loss.append(val_loss)
                hist.lr.append(lr)
                hist.epochs_run = epoch + 1
                if val_loss < hist.best_val_loss:
                    hist.best_val_loss, hist.best_epoch, since_best = val_loss, epoch, 0
                    best = {name: _snapshot(nets[name]) for name in restore}
                else:
                    since_best += 1
                bar.set_postfix({"val": f"{val_loss:.4g}", **{k: f"{sums[k]:.3g}" for k in names}}, refresh=False)
                if config.patience is not None and since_best >= config.patience:
                    hist.stopped_early = True
                    break
            bar.close()
    finally:
        for p, flag in zip(all_params, trainable):
            p.requires_grad_(flag)
    if best is None:
        warnings.warn("validation loss was never finite; keeping the last weights", RuntimeWarning)
    else:
        for name, state in best.items():
            nets[name].load_state_dict(state)
    for net in nets.values():
        net.train()
    return hist
