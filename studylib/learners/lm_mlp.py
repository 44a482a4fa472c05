"""A one-hidden-layer tanh network trained by Levenberg-Marquardt: a stand-in for MATLAB's
``fitnet(hidden)`` with ``trainlm``.

The network (in the [-1, 1]-mapped spaces)::

    A    = tanh(X @ W1.T + b1)        # (N, h)
    Yhat = A @ W2.T + b2              # (N, k)

Its weights are packed into one vector ``theta = [W1.ravel(), b1, W2.ravel(), b2]`` of length
``h*d + h + k*h + k``, and Levenberg-Marquardt minimises ``sum(r**2)`` over the flattened residual
vector ``r = (Yhat - Y).ravel()`` (sample-major: ``r[n*k + j] = Yhat[n, j] - Y[n, j]``) by
:func:`trainlm`, which follows MATLAB's ``trainlm``: the damped normal equations
``(J'J + mu I) dx = -J'r`` (:func:`lm_step`) on the analytic Jacobian :func:`jacobian`, with ``mu``
adapted by factors of 10.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from sklearn.preprocessing import MinMaxScaler

from ..trainer import split_indices
from .base import Learner

__all__ = ["LMMLPRegressor", "LMHistory", "n_weights", "unpack", "forward", "residuals", "jacobian",
           "nguyen_widrow_init", "lm_step", "trainlm"]


# ----------------------------------------------------------------------------- the network


def n_weights(d: int, h: int, k: int) -> int:
    """Length of ``theta`` for ``d`` inputs, ``h`` hidden units and ``k`` outputs."""
    return h * d + h + k * h + k


def unpack(theta: np.ndarray, d: int, h: int, k: int):
    """Split ``theta`` (P,) into ``W1`` (h, d), ``b1`` (h,), ``W2`` (k, h), ``b2`` (k,) (views)."""
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (n_weights(d, h, k),):
        raise ValueError(f"theta must have shape ({n_weights(d, h, k)},) for d={d}, h={h}, k={k}, got {theta.shape}")
    i1, i2, i3 = h * d, h * d + h, h * d + h + k * h
    return theta[:i1].reshape(h, d), theta[i1:i2], theta[i2:i3].reshape(k, h), theta[i3:]


def forward(theta: np.ndarray, X: np.ndarray, h: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Hidden activations ``A`` (N, h) and outputs ``Yhat`` (N, k) for inputs ``X`` (N, d)."""
    W1, b1, W2, b2 = unpack(theta, X.shape[1], h, k)
    A = np.tanh(X @ W1.T + b1)
    return A, A @ W2.T + b2


def residuals(theta: np.ndarray, X: np.ndarray, Y: np.ndarray, h: int) -> np.ndarray:
    """Flattened residuals ``(Yhat - Y).ravel()``, shape (N*k,), for ``X`` (N, d), ``Y`` (N, k)."""
    return (forward(theta, X, h, Y.shape[1])[1] - Y).ravel()


def jacobian(theta: np.ndarray, X: np.ndarray, Y: np.ndarray, h: int) -> np.ndarray:
    """Analytic Jacobian of :func:`residuals` with respect to ``theta``, shape (N*k, P).

    With ``G = 1 - A**2`` (the tanh derivative), for sample ``n`` and output ``j``::

        dr[n,j]/dW1[i,m] = W2[j,i] * G[n,i] * X[n,m]
        dr[n,j]/db1[i]   = W2[j,i] * G[n,i]
        dr[n,j]/dW2[l,i] = (j == l) * A[n,i]
        dr[n,j]/db2[l]   = (j == l)
    """
    N, d = X.shape
    k = Y.shape[1]
    W1, b1, W2, b2 = unpack(theta, d, h, k)
    A = np.tanh(X @ W1.T + b1)
    J = np.zeros((N, k, n_weights(d, h, k)))
    i1, i2, i3 = h * d, h * d + h, h * d + h + k * h
    dB1 = W2[None, :, :] * (1.0 - A**2)[:, None, :]                    # (N, k, h)
    J[:, :, :i1] = (dB1[:, :, :, None] * X[:, None, None, :]).reshape(N, k, h * d)
    J[:, :, i1:i2] = dB1
    for j in range(k):
        J[:, j, i2 + j * h:i2 + (j + 1) * h] = A
        J[:, j, i3 + j] = 1.0
    return J.reshape(N * k, -1)


def nguyen_widrow_init(d: int, h: int, k: int, rng: np.random.Generator) -> np.ndarray:
    """Nguyen-Widrow-like initial ``theta`` for inputs in [-1, 1].

    Hidden weight rows get random directions and norm ``beta = 0.7 * h**(1/d)``; hidden biases are
    spread evenly over ``[-beta, beta]`` (signed like the first weight of their row) so the units'
    active regions tile the input range.  Output weights are uniform in [-0.5, 0.5], output biases 0.
    (MATLAB's ``initnw`` follows the same idea but differs in detail.)
    """
    beta = 0.7 * h ** (1.0 / d)
    W1 = rng.uniform(-1.0, 1.0, (h, d))
    W1 *= beta / np.maximum(np.linalg.norm(W1, axis=1, keepdims=True), 1e-12)
    spread = np.linspace(-1.0, 1.0, h) if h > 1 else np.zeros(1)
    b1 = beta * spread * np.where(W1[:, 0] >= 0, 1.0, -1.0)
    W2 = rng.uniform(-0.5, 0.5, (k, h))
    return np.concatenate([W1.ravel(), b1, W2.ravel(), np.zeros(k)])


# ----------------------------------------------------------------------------- the learner


@dataclass
class LMHistory:
    """One entry per LM iteration ("epoch"), starting with the initial weights at epoch 0.

    ``train_mse``/``val_mse`` are mean squared errors in the [-1, 1]-mapped output space at the
    weights of each epoch.  ``best_epoch`` indexes these lists.  ``stop_reason`` is one of
    ``trainlm``'s stopping tests: ``"max_fail"``, ``"max_epochs"``, ``"min_grad"`` (the gradient of
    the training mse fell below ``min_grad``) or ``"mu_max"`` (no damping up to ``mu_max`` gave a
    step that lowers the training error).
    """

    train_mse: list[float] = field(default_factory=list)
    val_mse: list[float] = field(default_factory=list)
    best_epoch: int = 0
    best_val_mse: float = np.inf
    stop_reason: str = ""

    @property
    def epochs_run(self) -> int:
        """LM iterations performed (epoch 0, the initial weights, not counted)."""
        return max(len(self.val_mse) - 1, 0)


def lm_step(JtJ: np.ndarray, g: np.ndarray, mu: float) -> np.ndarray | None:
    """The damped Gauss-Newton step ``dx = -(J'J + mu I)^-1 J'r`` of ``trainlm``, by Cholesky, from
    ``JtJ = J'J`` and ``g = J'r`` (formed once an epoch, whatever the number of ``mu`` tried).

    ``None`` when ``J'J + mu I`` is not numerically positive definite (``trainlm`` then raises
    ``mu`` as after a failed step).
    """
    A = JtJ.copy()
    A[np.diag_indices_from(A)] += mu
    try:
        return -cho_solve(cho_factor(A), g)
    except np.linalg.LinAlgError:
        return None


def trainlm(theta0: np.ndarray, data, h: int, max_epochs: int, max_fail: int, mu: float = 1e-3,
            mu_dec: float = 0.1, mu_inc: float = 10.0, mu_max: float = 1e10, min_grad: float = 1e-7):
    """Levenberg-Marquardt as MATLAB's ``trainlm`` runs it, with validation early stopping.

    ``data`` is ``(X, Y, X_val, Y_val)`` in the mapped spaces.  Each epoch computes the Jacobian
    ``J`` at the current weights once, then tries ``dx = -(J'J + mu I)^-1 J'r`` with ``mu`` raised by
    ``mu_inc`` until the training mse falls; the step is taken and ``mu`` lowered by ``mu_dec``.
    Training stops on ``max_epochs``, on ``max_fail`` epochs in a row without a new best validation
    mse, when the gradient of the training mse (``2 J'r / (N k)``) has norm below ``min_grad``, or
    when ``mu`` exceeds ``mu_max``.  Returns the best-validation weights and the :class:`LMHistory`.
    (The defaults are ``trainlm``'s.)
    """
    X, Y, X_val, Y_val = data
    hist, theta, fails = LMHistory(), np.asarray(theta0, dtype=float).copy(), 0
    best = theta.copy()
    r = residuals(theta, X, Y, h)
    while True:
        hist.train_mse.append(float(np.mean(r**2)))
        hist.val_mse.append(_mse(theta, X_val, Y_val, h))
        if hist.val_mse[-1] < hist.best_val_mse:
            best, hist.best_val_mse, hist.best_epoch, fails = theta.copy(), hist.val_mse[-1], hist.epochs_run, 0
        else:
            fails += 1
        if fails >= max_fail:
            hist.stop_reason = "max_fail"
        elif hist.epochs_run >= max_epochs:
            hist.stop_reason = "max_epochs"
        if hist.stop_reason:
            return best, hist
        J = jacobian(theta, X, Y, h)
        JtJ, g = J.T @ J, J.T @ r
        if np.linalg.norm(g) * 2 / r.size < min_grad:
            hist.stop_reason = "min_grad"
            return best, hist
        perf = hist.train_mse[-1]
        while mu <= mu_max:
            dx = lm_step(JtJ, g, mu)
            if dx is not None:
                r2 = residuals(theta + dx, X, Y, h)
                if np.mean(r2**2) < perf:
                    theta, r, mu = theta + dx, r2, max(mu * mu_dec, 1e-20)
                    break
            mu *= mu_inc
        else:
            hist.stop_reason = "mu_max"
            return best, hist


def _mse(theta, X, Y, h) -> float:
    return float(np.mean(residuals(theta, X, Y, h) ** 2))


class LMMLPRegressor(Learner):
    """One tanh hidden layer + linear output, trained by Levenberg-Marquardt with early stopping.

    A stand-in for MATLAB's ``net = fitnet(hidden); net.trainFcn = 'trainlm'``: inputs and outputs
    are mapped to [-1, 1] (``mapminmax``; here ``MinMaxScaler(feature_range=(-1, 1))`` fitted on
    all of the ``X``/``y`` given to ``fit``), the weights start Nguyen-Widrow-like, and training
    stops when the validation error has not improved for ``max_fail`` consecutive epochs, or after
    ``max_epochs`` epochs; the best-validation weights are kept.

    Parameters
    ----------
    hidden : int
        Hidden units (MATLAB's ``hiddenSizes``, default 10 as in ``fitnet``).
    max_epochs : int
        Limit on LM iterations (``net.trainParam.epochs``).
    max_fail : int
        Consecutive epochs without a new best validation error before stopping
        (``net.trainParam.max_fail``).
    val_fraction : float
        Used when ``fit`` gets no ``X_val``: this fraction of the training data, chosen with
        ``seed``, becomes the validation set.  ``0``: the training error is monitored instead
        (training then stops on ``max_epochs``, ``min_grad`` or ``mu_max``, since every accepted
        step lowers it).
    seed : int
        Seeds the initial weights and the validation split.

    Attributes
    ----------
    theta_ : ndarray, shape (P,)
        Best-validation weights, packed as described in the module docstring.
    history_ : LMHistory
        Train/validation mse per epoch.

    Notes
    -----
    :func:`trainlm` runs the fit.  Until December 2026 this learner called MINPACK
    (``scipy.optimize.least_squares(method="lm")``), a trust-region variant of LM that factors the
    whole (N*k, P) Jacobian by QR at every iteration; ``benchmarks/bench_lm_scale.py`` measured that
    14-22x slower than the normal equations at study 06's sizes (25 s against 1.2 s a step on the
    Fetch's 16,000 samples), and its damping was not ``trainlm``'s.

    As ``fitnet``'s default input processing (``removeconstantrows`` before ``mapminmax``), an
    input column that is constant over the data given to ``fit`` is dropped (``_keep``).

    Differences from MATLAB's ``trainlm`` (worth stating when a study compares numbers):

    - **Damping and stopping** are ``trainlm``'s, with its defaults (``mu`` 1e-3, ``mu_dec`` 0.1,
      ``mu_inc`` 10, ``mu_max`` 1e10, ``min_grad`` 1e-7); its ``goal`` (0) and ``time`` (inf) tests
      are left out, as their defaults never stop a fit.  The gradient compared with ``min_grad``
      is that of the mse here (``2 J'r / (N k)``).
    - **Error weighting.** Residuals are taken in the [-1, 1]-mapped output space, so each output
      counts equally.  MATLAB by default (``performParam.normalization = 'none'``) measures mse on
      the outputs in their original units, so wide-range outputs dominate there.
    - **Data division.** MATLAB's default ``dividerand`` splits 70/15/15 into train/val/test; here
      only a validation part is split off (the test set is the study's business).  The scaling
      is fitted on the ``X``/``y`` passed to ``fit`` (an internally split validation part
      included, as MATLAB does; an explicit ``X_val`` is not used for the scaling).
    - **Initialisation** is Nguyen-Widrow-like (:func:`nguyen_widrow_init`), not ``initnw``'s exact
      recipe, and draws from numpy rather than MATLAB's RNG, so no run matches MATLAB bit for bit.
    - **Cost.** Each epoch forms ``J'J`` (BLAS) once and solves a P x P system per ``mu`` tried;
      ``trainlm``'s ``mem_reduc`` trade of memory for time is not offered.
    """

    def __init__(self, hidden: int = 10, max_epochs: int = 1000, max_fail: int = 6, val_fraction: float = 0.15,
                 seed: int = 0):
        self.hidden = hidden
        self.max_epochs = max_epochs
        self.max_fail = max_fail
        self.val_fraction = val_fraction
        self.seed = seed

    def _make_x_scaler(self):
        return MinMaxScaler(feature_range=(-1, 1))

    def _make_y_scaler(self):
        return MinMaxScaler(feature_range=(-1, 1))

    def _check_params(self) -> None:
        for name in ("hidden", "max_epochs", "max_fail"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name} must be an int >= 1, got {value!r}")
        if not 0 <= self.val_fraction < 1:
            raise ValueError(f"val_fraction must be in [0, 1), got {self.val_fraction!r}")

    def _split(self, X, Y, X_val, Y_val):
        """Training and validation arrays (the validation pair may be the training pair itself)."""
        if X_val is not None:
            return X, Y, X_val, Y_val
        if self.val_fraction == 0:
            return X, Y, X, Y
        fit_idx, val_idx = split_indices(len(X), (1 - self.val_fraction, self.val_fraction), self.seed)
        if len(fit_idx) == 0 or len(val_idx) == 0:
            raise ValueError(f"val_fraction={self.val_fraction} leaves an empty train or validation part "
                             f"of {len(X)} samples; pass X_val/y_val explicitly")
        return X[fit_idx], Y[fit_idx], X[val_idx], Y[val_idx]

    def _fit(self, X, Y, X_val, Y_val):
        self._check_params()
        # fitnet's input processing starts with removeconstantrows: an input that never changes over
        # the data given to fit carries nothing and is dropped (its weights would only ride on mu)
        keep = np.ptp(X, axis=0) > 0
        if not keep.any():
            raise ValueError("every input column is constant over the data given to fit: nothing to learn from")
        self._keep = keep
        X = X[:, keep]
        X_val = None if X_val is None else X_val[:, keep]
        data = self._split(X, Y, X_val, Y_val)
        X, Y = data[0], data[1]
        h, (n, d), k = int(self.hidden), X.shape, Y.shape[1]
        P = n_weights(d, h, k)
        if n * k < P:
            raise ValueError(f"Levenberg-Marquardt needs at least as many residuals as weights: {n} training "
                             f"samples x {k} outputs = {n * k} < {P} weights; use fewer hidden units or more data")
        theta0 = nguyen_widrow_init(d, h, k, np.random.default_rng(self.seed))
        self.theta_, self.history_ = trainlm(theta0, data, h, self.max_epochs, self.max_fail)
        self._shape = (d, h, k)

    # storage: the base class keeps the fitted weights; the layer shape and the LM history are this
    # learner's own (kept here, so that the MLP and DeLaN storage, and what was stored with it, stay)
    def to_arrays(self) -> dict:
        arrays = super().to_arrays()
        arrays["lm/shape"] = np.asarray(self._shape, dtype=np.int64)
        arrays["lm/keep"] = np.asarray(self._keep, dtype=bool)
        return arrays

    def load_arrays(self, arrays) -> "LMMLPRegressor":
        import json

        arrays = dict(arrays)
        meta = json.loads(np.asarray(arrays["meta"], dtype=np.uint8).tobytes().decode())
        history = meta["histories"].pop("history_")
        arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
        super().load_arrays(arrays)
        self.history_ = LMHistory(**history)
        self._shape = tuple(int(v) for v in arrays["lm/shape"])
        self._keep = np.asarray(arrays["lm/keep"], dtype=bool)
        return self

    def _predict(self, X):
        return forward(self.theta_, X[:, self._keep], self._shape[1], self._shape[2])[1]

    @property
    def n_parameters(self) -> int:
        """Number of weights and biases, ``h*d + h + k*h + k``."""
        self._check_fitted()
        return self.theta_.size
