"""DeLaN with a term for the non-conservative forces, two ways (paper 01, section 1, and its refs. 7, 9).

A Lagrangian network models only conservative forces, so damping and friction are outside it.
Two published remedies, both built here on :class:`~studylib.learners.delan.DeLaNNet` (the
physics layer is not copied) and trained, seeds together, through the one trainer:

- :class:`FrictionDeLaNRegressor`: DeLaN plus a learned joint friction law, as the DeLaN authors'
  continuous-time models add one (Lutter and Peters, paper 01's ref. 9): per joint a viscous and a
  Coulomb coefficient, each kept non-negative by a softplus, ``F = F_DeLaN + f_v·q' + f_c·tanh(q'/v_c)``
  (``v_c`` a fixed smoothing speed). Its friction force always takes power, ``q'ᵀ F_f >= 0``.
- :class:`DeLaNFNNRegressor`: DeLaN and a parallel feed-forward network of ``[q, q', q'']``,
  trained simultaneously on their sum (Liu et al., paper 01's ref. 7), the FNN's output penalised
  (``penalty`` times its mean square) so that the conservative part is left to DeLaN. Paper 01
  notes that the result depends strongly on that factor.

Paper 01's own scheme (DeLaN first, then an FNN on its residual) needs no new network: it is two
fits of the shared learners, done by the study that uses it.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from ..seeds import check_seeds
from ..trainer import TrainConfig, split_indices, train
from .delan import DeLaNNet, DeLaNRegressor
from .mlp import SeedBatchedMLP

__all__ = ["FrictionDeLaNNet", "FrictionDeLaNRegressor", "DeLaNFNNNet", "DeLaNFNNRegressor"]


class FrictionDeLaNNet(nn.Module):
    """A :class:`DeLaNNet` of S seeds plus a per-seed, per-joint friction law (module docstring).

    ``forward`` maps (S, B, 3n) = [q, q', q''] to forces (S, B, n); :meth:`friction` gives the
    friction part alone. ``v_c``: the Coulomb term's smoothing speed (rad/s)."""

    def __init__(self, delan: DeLaNNet, v_c: float = 0.01):
        super().__init__()
        if not (v_c > 0 and math.isfinite(v_c)):
            raise ValueError(f"v_c must be a positive finite speed, got {v_c!r}")
        self.delan, self.v_c = delan, float(v_c)
        S, n = delan.n_seeds, delan.n_dof
        # softplus(-4) ~ 0.018: the law starts near zero, one coefficient a joint and seed
        self.raw_viscous = nn.Parameter(torch.full((S, 1, n), -4.0))
        self.raw_coulomb = nn.Parameter(torch.full((S, 1, n), -4.0))

    @property
    def coefficients(self) -> tuple[torch.Tensor, torch.Tensor]:
        """(f_v, f_c), each (S, n): viscous (N s/rad) and Coulomb (N) coefficients, >= 0."""
        sp = nn.functional.softplus
        return sp(self.raw_viscous)[:, 0], sp(self.raw_coulomb)[:, 0]

    def friction(self, qd: torch.Tensor) -> torch.Tensor:
        """The friction force (S, B, n) the law adds at velocities ``qd`` (S, B, n) or (B, n)."""
        sp = nn.functional.softplus
        return sp(self.raw_viscous) * qd + sp(self.raw_coulomb) * torch.tanh(qd / self.v_c)

    def forward(self, X: torch.Tensor) -> torch.Tensor:
        n = self.delan.n_dof
        return self.delan(X) + self.friction(X[..., n:2 * n])


class DeLaNFNNNet(nn.Module):
    """A :class:`DeLaNNet` and a :class:`SeedBatchedMLP` of ``[q, q', q'']`` in parallel (S seeds).

    ``forward`` returns (S, B, 2n): the summed force, then the FNN's part (what the penalty reads);
    :meth:`force` the sum alone. ``x_offset``/``x_scale`` (3n,): the FNN's fixed input map."""

    def __init__(self, delan: DeLaNNet, fnn: SeedBatchedMLP, x_offset, x_scale):
        super().__init__()
        self.delan, self.fnn = delan, fnn
        self.register_buffer("x_offset", torch.as_tensor(np.asarray(x_offset, float)).float())
        self.register_buffer("x_scale", torch.as_tensor(np.asarray(x_scale, float)).float())

    def forward(self, X: torch.Tensor) -> torch.Tensor:
        S = self.delan.n_seeds
        Xs = X.expand(S, *X.shape[-2:]) if X.ndim == 2 else X
        nc = self.fnn((Xs - self.x_offset) * self.x_scale)
        return torch.cat([self.delan(Xs) + nc, nc], dim=-1)

    def force(self, X: torch.Tensor) -> torch.Tensor:
        return self.forward(X)[..., :self.delan.n_dof]


class _Composite(DeLaNRegressor):
    """What both variants share: DeLaNRegressor's checks, validation split, q map and scoring,
    with the composite network built and predicted by the subclass."""

    def _composite(self, delan: DeLaNNet, X: np.ndarray) -> nn.Module:
        raise NotImplementedError

    def _loss(self):
        return None  # the trainer's per-seed MSE

    def _fit(self, X, Y, X_val, Y_val):
        n = self.n_dof
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n_dof must be a positive int, got {n!r}")
        if X.shape[1] != 3 * n or Y.shape[1] != n:
            raise ValueError(f"X must be (N, {3 * n}) = [q, qd, qdd] and y (N, {n}); got {X.shape}, {Y.shape}")
        if self.loss != "mse":
            raise ValueError(f"{type(self).__name__} trains on the mean squared error only, got loss={self.loss!r}")
        config = TrainConfig() if self.config is None else self.config
        if X_val is None and config.val_fraction > 0:  # as DeLaNRegressor: one split shared by the seeds
            fit_idx, val_idx = split_indices(len(X), (1 - config.val_fraction, config.val_fraction), config.seed)
            if len(fit_idx) == 0 or len(val_idx) == 0:
                raise ValueError(f"val_fraction={config.val_fraction} leaves an empty part of {len(X)} samples")
            X, Y, X_val, Y_val = X[fit_idx], Y[fit_idx], X[val_idx], Y[val_idx]
        elif X_val is None:
            X_val, Y_val = X, Y
        seeds = check_seeds(self.seeds)
        offset, scale = self._q_map(X[:, :n])
        delan = DeLaNNet(n, self.hidden, self.activation, seeds, offset, scale, self.diag_activation,
                         self.potential_activation, self.diag_shift, self.mass_scale, self.potential_scale)
        self.model_ = self._composite(delan, X)
        self.histories_ = train(self.model_, X, Y, config, X_val, Y_val, loss_fn=self._loss(), seeds=seeds)
        self.model_.eval()
        self.seeds_ = seeds
        tr, va = self._errors(X, Y), self._errors(X_val, Y_val)
        self.train_mae_dof_, self.val_mae_dof_ = tr, va
        self.train_mae_, self.val_mae_ = tr.mean(1), va.mean(1)
        self.best_index_ = int(np.argmin(self.val_mae_))
        self.best_seed_ = seeds[self.best_index_]

    def parts(self, X, seed=None):
        raise NotImplementedError(f"{type(self).__name__} gives forces (predict, predict_all), not DeLaN's parts")

    def predict(self, X, seed=None) -> np.ndarray:
        """Forces (N, n) with one seed (default the best: smallest validation MAE)."""
        return self.predict_all(X)[self._index(seed)]


class FrictionDeLaNRegressor(_Composite):
    """DeLaN plus a learned joint friction law (:class:`FrictionDeLaNNet`); parameters as
    :class:`DeLaNRegressor`, and ``v_c`` (rad/s) the Coulomb term's smoothing speed. Attributes as
    there, and ``friction_`` = (f_v, f_c) (S, n) arrays after the fit."""

    def __init__(self, n_dof: int = 2, hidden=(32,) * 8, activation: str = "tanh", seeds=tuple(range(10)),
                 config: TrainConfig | None = None, loss: str = "mse", q_scaling: str | None = "minmax",
                 diag_activation: str = "softplus", potential_activation: str = "softplus",
                 diag_shift: float = 1e-3, mass_scale: float = 1.0, potential_scale: float = 1.0, v_c: float = 0.01):
        super().__init__(n_dof, hidden, activation, seeds, config, loss, q_scaling, diag_activation,
                         potential_activation, diag_shift, mass_scale, potential_scale)
        self.v_c = v_c

    def _composite(self, delan, X):
        return FrictionDeLaNNet(delan, self.v_c)

    def _fit(self, X, Y, X_val, Y_val):
        super()._fit(X, Y, X_val, Y_val)
        self.friction_ = tuple(c.detach().double().numpy() for c in self.model_.coefficients)

    def _fitted_module(self):
        delan = DeLaNNet(self.n_dof, self.hidden, self.activation, self.seeds_, None, None, self.diag_activation,
                         self.potential_activation, self.diag_shift, self.mass_scale, self.potential_scale)
        return FrictionDeLaNNet(delan, self.v_c)

    @torch.no_grad()
    def _forces(self, X: np.ndarray, index: int | None) -> np.ndarray:
        F = self.model_(torch.as_tensor(X, dtype=torch.float32))
        return (F if index is None else F[index:index + 1]).double().numpy()


class DeLaNFNNRegressor(_Composite):
    """DeLaN and a parallel FNN trained simultaneously (:class:`DeLaNFNNNet`), the FNN's output
    penalised by ``penalty`` times its mean square. Parameters as :class:`DeLaNRegressor`, and
    ``fnn_hidden`` (tuple of int) the FNN's tanh layers; its inputs z-scored on the training data."""

    def __init__(self, n_dof: int = 2, hidden=(32,) * 8, activation: str = "tanh", seeds=tuple(range(10)),
                 config: TrainConfig | None = None, loss: str = "mse", q_scaling: str | None = "minmax",
                 diag_activation: str = "softplus", potential_activation: str = "softplus",
                 diag_shift: float = 1e-3, mass_scale: float = 1.0, potential_scale: float = 1.0,
                 fnn_hidden=(32, 32), penalty: float = 0.1):
        super().__init__(n_dof, hidden, activation, seeds, config, loss, q_scaling, diag_activation,
                         potential_activation, diag_shift, mass_scale, potential_scale)
        self.fnn_hidden = fnn_hidden
        self.penalty = penalty

    def _composite(self, delan, X):
        if not (self.penalty >= 0 and math.isfinite(self.penalty)):
            raise ValueError(f"penalty must be a finite number >= 0, got {self.penalty!r}")
        sd = X.std(0)
        fnn = SeedBatchedMLP(X.shape[1], tuple(self.fnn_hidden), self.n_dof, "tanh", seeds=delan.seeds)
        return DeLaNFNNNet(delan, fnn, X.mean(0), 1 / np.where(sd > 0, sd, 1.0))

    def _fitted_module(self):
        delan = DeLaNNet(self.n_dof, self.hidden, self.activation, self.seeds_, None, None, self.diag_activation,
                         self.potential_activation, self.diag_shift, self.mass_scale, self.potential_scale)
        fnn = SeedBatchedMLP(3 * self.n_dof, tuple(self.fnn_hidden), self.n_dof, "tanh", seeds=self.seeds_)
        return DeLaNFNNNet(delan, fnn, np.zeros(3 * self.n_dof), np.ones(3 * self.n_dof))

    def _loss(self):
        n, lam = self.n_dof, float(self.penalty)

        def loss(pred, target):  # one seed's (B, 2n) against (B, n)
            return torch.mean((pred[:, :n] - target) ** 2) + lam * torch.mean(pred[:, n:] ** 2)

        return loss

    @torch.no_grad()
    def _forces(self, X: np.ndarray, index: int | None) -> np.ndarray:
        F = self.model_.force(torch.as_tensor(X, dtype=torch.float32))
        return (F if index is None else F[index:index + 1]).double().numpy()
