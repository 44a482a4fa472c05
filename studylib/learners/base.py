"""The shape every learner shares: scikit-learn style ``fit(X, y, X_val=None, y_val=None)`` / ``predict(X)``.

:class:`Learner` does the bookkeeping once so each learner only writes its model:

- checks shapes (``X`` is (N, d), or (N, L, d) for a sequence learner whose ``input_ndim`` is 3;
  ``y`` is (N,) or (N, k); finite values; validation set likewise),
- scales ``X`` (and optionally ``y``) with scalers fitted on the training data only; scalers act
  on the last axis (the features), so a sequence's time steps share one scaler,
- calls the subclass's ``_fit(X, Y, X_val, Y_val)`` / ``_predict(X)`` with scaled arrays
  (``X`` of ``input_ndim`` dimensions, ``Y`` 2-D),
- un-scales predictions and returns them with the same ndim as the ``y`` given to ``fit``.

Subclasses choose their scalers by overriding :meth:`Learner._make_x_scaler` /
:meth:`Learner._make_y_scaler` (default: ``StandardScaler`` when ``scale_X`` / ``scale_y`` is set).
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.exceptions import NotFittedError
from sklearn.preprocessing import StandardScaler

__all__ = ["Learner", "TorchLearner", "check_X", "check_X_y", "LOSSES", "loss_function"]


def _mae(pred, target):
    import torch

    return torch.nn.functional.l1_loss(pred, target)


def _mse(pred, target):
    import torch

    return torch.nn.functional.mse_loss(pred, target)


_mae.kernel_loss, _mse.kernel_loss = "mae", "mse"  # what the trainer's numba backend computes for them

# Training losses a torch learner can be asked for by name (passed to the trainer as loss_fn).
LOSSES = {"mse": _mse, "mae": _mae}


def loss_function(name: str):
    """The training loss called ``name`` (a key of :data:`LOSSES`), else ValueError."""
    if name not in LOSSES:
        raise ValueError(f"unknown loss {name!r}; accepted: {', '.join(LOSSES)}")
    return LOSSES[name]


def check_X(X, name: str = "X", n_features: int | None = None, ndim: int = 2) -> np.ndarray:
    """Return ``X`` as a finite float64 array of shape (N, d) (``ndim=2``) or (N, L, d)
    (``ndim=3``, sequences of L steps), else raise ValueError.

    Parameters
    ----------
    X : array-like, shape (N, d) or (N, L, d)
    name : str
        Used in error messages.
    n_features : int, optional
        Required size ``d`` of the last axis (the number seen in ``fit``).
    ndim : {2, 3}
        Required number of dimensions.
    """
    X = np.asarray(X, dtype=float)
    if ndim not in (2, 3):
        raise ValueError(f"ndim must be 2 or 3, got {ndim!r}")
    if X.ndim != ndim:
        if ndim == 2:
            hint = " (use X.reshape(-1, 1) for a single feature)" if X.ndim == 1 else ""
            raise ValueError(f"{name} must be 2-D (n_samples, n_features), got shape {X.shape}{hint}")
        raise ValueError(f"{name} must be 3-D (n_samples, n_steps, n_features), got shape {X.shape}")
    if X.shape[0] == 0:
        raise ValueError(f"{name} has no samples (shape {X.shape})")
    if n_features is not None and X.shape[-1] != n_features:
        raise ValueError(f"{name} has {X.shape[-1]} features, but the learner was fitted with {n_features}")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return X


def check_X_y(X, y, names: tuple[str, str] = ("X", "y"), n_features: int | None = None,
              n_outputs: int | None = None, ndim: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Validate a data pair; return ``X`` as (N, d) and ``y`` as a 2-D (N, k) float64 array.

    Parameters
    ----------
    X : array-like, shape (N, d), or (N, L, d) with ``ndim=3``
    y : array-like, shape (N,) or (N, k)
    names : (str, str)
        Used in error messages.
    n_features, n_outputs : int, optional
        Required ``d`` and ``k``.
    ndim : {2, 3}
        Passed to :func:`check_X`.
    """
    X = check_X(X, names[0], n_features, ndim)
    y = np.asarray(y, dtype=float)
    if y.ndim not in (1, 2):
        raise ValueError(f"{names[1]} must be 1-D (n_samples,) or 2-D (n_samples, n_outputs), got shape {y.shape}")
    if y.shape[0] != X.shape[0]:
        raise ValueError(f"{names[0]} has {X.shape[0]} samples but {names[1]} has {y.shape[0]}")
    y2 = y.reshape(len(y), -1)
    if n_outputs is not None and y2.shape[1] != n_outputs:
        raise ValueError(f"{names[1]} has {y2.shape[1]} outputs, but {names[0]}/y in fit had {n_outputs}")
    if not np.all(np.isfinite(y2)):
        raise ValueError(f"{names[1]} contains NaN or infinite values")
    return X, y2


class Learner(RegressorMixin, BaseEstimator):
    """Base class: validation, scaling and the ``fit``/``predict`` template.

    Subclasses implement ``_fit(X, Y, X_val, Y_val)`` and ``_predict(X) -> (N, k)``, where all
    arrays are 2-D and already scaled; ``X_val``/``Y_val`` are ``None`` when no validation set
    was given.  Fitted attributes: ``n_features_in_``, ``n_outputs_``, ``x_scaler_``,
    ``y_scaler_`` (``None`` when not scaling).

    ``score(X, y)`` (coefficient of determination R²) comes from scikit-learn's ``RegressorMixin``,
    and ``get_params``/``set_params``/``clone`` from ``BaseEstimator``.
    """

    scale_X: bool = True
    scale_y: bool = False
    input_ndim: int = 2  # 3 for sequence learners: X is (N, L, d)

    # -- hooks for subclasses
    def _make_x_scaler(self):
        """A fresh, unfitted scaler for X, or ``None`` to leave X as is."""
        return StandardScaler() if self.scale_X else None

    def _make_y_scaler(self):
        """A fresh, unfitted scaler for y, or ``None`` to leave y as is."""
        return StandardScaler() if self.scale_y else None

    def _fit(self, X: np.ndarray, Y: np.ndarray, X_val: np.ndarray | None, Y_val: np.ndarray | None) -> None:
        raise NotImplementedError

    def _predict(self, X: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    # -- public API
    def fit(self, X, y, X_val=None, y_val=None):
        """Fit on ``X`` (N, d) and ``y`` (N,) or (N, k); optional validation set of the same kind.

        Returns
        -------
        self
        """
        X, Y = check_X_y(X, y, ndim=self.input_ndim)
        if (X_val is None) != (y_val is None):
            raise ValueError("give both X_val and y_val, or neither")
        self._y_ndim = np.ndim(y)
        self.n_features_in_, self.n_outputs_ = X.shape[-1], Y.shape[1]
        if X_val is not None:
            X_val, Y_val = check_X_y(X_val, y_val, ("X_val", "y_val"), self.n_features_in_, self.n_outputs_,
                                     ndim=self.input_ndim)
        else:
            Y_val = None
        self.x_scaler_ = self._make_x_scaler()
        self.y_scaler_ = self._make_y_scaler()
        if self.x_scaler_ is not None:
            self.x_scaler_.fit(X.reshape(-1, X.shape[-1]))
        if self.y_scaler_ is not None:
            self.y_scaler_.fit(Y)
        self._fit(self._scale_X(X), self._scale_Y(Y),
                  None if X_val is None else self._scale_X(X_val),
                  None if Y_val is None else self._scale_Y(Y_val))
        return self

    def predict(self, X) -> np.ndarray:
        """Predict for ``X`` (M, d).

        Returns
        -------
        ndarray, shape (M,) or (M, k)
            ``(M,)`` when ``fit`` was given a 1-D ``y``, else ``(M, k)``.
        """
        self._check_fitted()
        X = check_X(X, "X", self.n_features_in_, self.input_ndim)
        Y = np.asarray(self._predict(self._scale_X(X)), dtype=float)
        if self.y_scaler_ is not None:
            Y = self.y_scaler_.inverse_transform(Y)
        return Y[:, 0] if self._y_ndim == 1 else Y

    # -- storage: a fitted learner as named arrays (the cache's format: no pickle)
    def _fitted_module(self):
        """A fresh module of the fitted ``model_``'s shape, for :meth:`load_arrays` to fill
        (override where the learner has a torch model)."""
        raise NotImplementedError(f"{type(self).__name__} cannot be restored from arrays")

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The fitted learner as ``{name: array}``: its parameters (as a check), every fitted
        attribute, the scalers' fitted attributes, the model's ``state_dict`` and the training
        histories. :meth:`load_arrays` on an unfitted learner of the same parameters restores it,
        predictions bit for bit."""
        import dataclasses
        import json

        self._check_fitted()
        arrays, meta = {}, {"params": repr(sorted(self.get_params(deep=False).items())), "attrs": {},
                            "scalers": {}, "histories": {}}
        for name, value in vars(self).items():
            if not (name.endswith("_") and not name.startswith("_")) and name != "_y_ndim":
                continue
            if name == "model_":
                for k, v in value.state_dict().items():
                    arrays[f"model_/{k}"] = v.detach().cpu().numpy()
            elif name in ("x_scaler_", "y_scaler_"):
                meta["scalers"][name] = None if value is None else {}
                for k, v in ({} if value is None else vars(value)).items():
                    if k.endswith("_"):
                        if isinstance(v, np.ndarray):
                            arrays[f"{name}/{k}"] = v
                        else:
                            meta["scalers"][name][k] = v.item() if isinstance(v, np.generic) else v
            elif name in ("history_", "histories_"):
                many = isinstance(value, (list, tuple))
                meta["histories"][name] = [dataclasses.asdict(h) for h in value] if many else dataclasses.asdict(value)
            elif isinstance(value, np.ndarray):
                arrays[f"attr/{name}"] = value
            else:
                meta["attrs"][name] = value.item() if isinstance(value, np.generic) else value
                if isinstance(value, tuple):
                    meta.setdefault("tuples", []).append(name)
        arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
        return arrays

    def load_arrays(self, arrays) -> "Learner":
        """Restore what :meth:`to_arrays` stored into this unfitted learner (same parameters, else
        ValueError); returns self."""
        import json

        from ..trainer import History

        meta = json.loads(np.asarray(arrays["meta"], dtype=np.uint8).tobytes().decode())
        mine = repr(sorted(self.get_params(deep=False).items()))
        if meta["params"] != mine:
            raise ValueError(f"stored {type(self).__name__} has other parameters:\n  stored {meta['params']}\n  here   {mine}")
        for name, value in meta["attrs"].items():
            setattr(self, name, tuple(value) if name in meta.get("tuples", ()) else value)
        for name, a in arrays.items():
            if name.startswith("attr/"):
                setattr(self, name[5:], np.array(a))
        for name, attrs in meta["scalers"].items():
            scaler = None if attrs is None else (self._make_x_scaler() if name == "x_scaler_" else self._make_y_scaler())
            if scaler is not None:
                for k, v in attrs.items():
                    setattr(scaler, k, v)
                for k, a in arrays.items():
                    if k.startswith(f"{name}/"):
                        setattr(scaler, k.split("/", 1)[1], np.array(a))
            setattr(self, name, scaler)
        for name, h in meta["histories"].items():
            setattr(self, name, [History(**x) for x in h] if isinstance(h, list) else History(**h))
        state = {k.split("/", 1)[1]: a for k, a in arrays.items() if k.startswith("model_/")}
        if state:
            import torch

            module = self._fitted_module()
            module.load_state_dict({k: torch.as_tensor(np.array(a)) for k, a in state.items()})
            self.model_ = module.eval()
        return self

    # -- helpers
    def _check_fitted(self) -> None:
        if not hasattr(self, "n_features_in_"):
            raise NotFittedError(f"this {type(self).__name__} is not fitted yet; call fit(X, y) first")

    def _scale_X(self, X: np.ndarray) -> np.ndarray:
        if self.x_scaler_ is None:
            return X
        return self.x_scaler_.transform(X.reshape(-1, X.shape[-1])).reshape(X.shape)

    def _scale_Y(self, Y: np.ndarray) -> np.ndarray:
        return Y if self.y_scaler_ is None else self.y_scaler_.transform(Y)


class TorchLearner(Learner):
    """A :class:`Learner` whose model is a torch ``nn.Module`` trained by :func:`studylib.trainer.train`.

    Subclasses keep their hyper-parameters as attributes (with ``loss``, ``config`` and ``seed``)
    and implement ``_check_hyperparameters()`` (raise ValueError on a bad one; called before
    anything is seeded or built) and ``_build(n_in, n_out) -> nn.Module``. ``_fit`` seeds with ``seed``, builds, and trains with ``config`` (its seed
    replaced by ``seed``) on the named loss, so one number fixes the whole fit.

    Fitted attributes: ``model_`` (in eval mode, holding the best-validation weights) and
    ``history_`` (:class:`studylib.trainer.History`, losses in the scaled units the net sees).
    """

    loss: str = "mse"
    config = None
    seed: int = 0

    def _check_hyperparameters(self) -> None:
        """Raise ValueError naming a bad hyper-parameter (override in subclasses)."""

    def _build(self, n_in: int, n_out: int):
        raise NotImplementedError

    def _fitted_module(self):
        return self._build(self.n_features_in_, self.n_outputs_)

    def _fit(self, X, Y, X_val, Y_val):
        from dataclasses import replace

        from ..trainer import TrainConfig, set_seed, train

        config = replace(TrainConfig() if self.config is None else self.config, seed=self.seed)
        loss_fn = loss_function(self.loss)
        self._check_hyperparameters()
        set_seed(self.seed)
        self.model_ = self._build(X.shape[-1], Y.shape[1])
        # the default MSE goes as loss_fn=None, so the trainer keeps its output-shape check
        self.history_ = train(self.model_, X, Y, config, X_val, Y_val,
                              loss_fn=None if self.loss == "mse" else loss_fn)
        self.model_.eval()

    def _predict(self, X):
        import torch

        self.model_.eval()
        with torch.no_grad():
            return self.model_(torch.as_tensor(X, dtype=torch.float32)).numpy().astype(float)

    @property
    def n_parameters(self) -> int:
        """Number of trainable weights and biases of the fitted network."""
        self._check_fitted()
        return sum(p.numel() for p in self.model_.parameters() if p.requires_grad)
