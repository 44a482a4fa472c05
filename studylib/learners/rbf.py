"""A Gaussian radial-basis-function network with linear output weights solved in closed form."""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist
from sklearn.cluster import KMeans

from .base import Learner

__all__ = ["RBFRegressor", "gaussian_design", "nearest_centre_spread"]


def gaussian_design(X: np.ndarray, centres: np.ndarray, spread: float) -> np.ndarray:
    """Basis matrix ``Phi[n, m] = exp(-||X[n] - centres[m]||**2 / (2 * spread**2))``, shape (N, M)."""
    return np.exp(-cdist(X, centres, "sqeuclidean") / (2.0 * spread**2))


def nearest_centre_spread(centres: np.ndarray, X: np.ndarray | None = None) -> float:
    """The default width: the mean distance from each centre to its nearest other centre.

    With a single centre there is no neighbour; then the root-mean-square distance of the
    training points ``X`` to it is used.
    """
    if len(centres) == 1:
        return float(np.sqrt(np.mean(cdist(X, centres, "sqeuclidean"))))
    D = cdist(centres, centres)
    np.fill_diagonal(D, np.inf)
    return float(D.min(axis=1).mean())


class RBFRegressor(Learner):
    """Gaussian RBF network: ``y = Phi(X) @ W + b`` with fixed centres and one common width.

    Parameters
    ----------
    n_centers : int
        Number of Gaussian units ``M``.  Must not exceed the number of training samples
        (``fit`` raises ValueError rather than silently using fewer units).
    spread : float, optional
        Width ``s`` of every Gaussian, in the (scaled) input space.  ``None``: the mean distance
        from each centre to its nearest other centre (:func:`nearest_centre_spread`), which makes
        neighbouring units overlap about one standard deviation apart.
    centers : {"kmeans", "random"}
        ``"kmeans"``: scikit-learn ``KMeans`` cluster centres of the training inputs
        (``n_init=1``, ``random_state=seed``).  ``"random"``: a random subset of the training
        points without replacement; with ``n_centers`` = N that is every training point, which
        gives an interpolating network when ``ridge`` is ~0.
    ridge : float
        Tikhonov penalty ``ridge * ||W||**2`` added to the squared error (the bias is not
        penalised).  The basis values lie in (0, 1], so ``ridge`` is on that absolute scale.
    scale_X : bool
        Z-score inputs (``StandardScaler`` fitted on the training X) before computing distances.
    seed : int
        Seeds the choice of centres.

    Attributes
    ----------
    centers_ : ndarray, shape (M, d)
        Centres in the scaled input space.
    spread_ : float
        The width used.
    coef_ : ndarray, shape (M, k)
        Output weights.
    intercept_ : ndarray, shape (k,)
        Output biases.

    Notes
    -----
    The validation set accepted by ``fit`` is ignored: the output layer is solved in closed form
    and nothing is tuned on it.
    """

    def __init__(self, n_centers: int = 100, spread: float | None = None, centers: str = "kmeans",
                 ridge: float = 1e-8, scale_X: bool = True, seed: int = 0):
        self.n_centers = n_centers
        self.spread = spread
        self.centers = centers
        self.ridge = ridge
        self.scale_X = scale_X
        self.seed = seed

    def _check_params(self, n_samples: int) -> None:
        m = self.n_centers
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
            raise ValueError(f"n_centers must be an int >= 1, got {m!r}")
        if m > n_samples:
            raise ValueError(f"n_centers={m} exceeds the {n_samples} training samples; use n_centers <= {n_samples}")
        if self.centers not in ("kmeans", "random"):
            raise ValueError(f"centers must be 'kmeans' or 'random', got {self.centers!r}")
        if self.spread is not None and not self.spread > 0:
            raise ValueError(f"spread must be > 0 or None, got {self.spread!r}")
        if not self.ridge >= 0:
            raise ValueError(f"ridge must be >= 0, got {self.ridge!r}")

    def _choose_centres(self, X: np.ndarray) -> np.ndarray:
        if self.centers == "random":
            idx = np.random.default_rng(self.seed).choice(len(X), size=self.n_centers, replace=False)
            return X[np.sort(idx)].copy()
        km = KMeans(n_clusters=self.n_centers, n_init=1, random_state=self.seed).fit(X)
        return km.cluster_centers_

    def _fit(self, X, Y, X_val, Y_val):
        self._check_params(len(X))
        self.centers_ = self._choose_centres(X)
        s = nearest_centre_spread(self.centers_, X) if self.spread is None else float(self.spread)
        if not s > 0:
            raise ValueError("the heuristic spread is 0 (all centres coincide); pass spread explicitly")
        self.spread_ = s
        self.coef_, self.intercept_ = self._solve(gaussian_design(X, self.centers_, s), Y)

    def _solve(self, Phi: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Least squares for ``[W; b]`` on ``[Phi, 1]``, with rows ``sqrt(ridge) * [I, 0]`` appended."""
        N, M = Phi.shape
        A = np.hstack([Phi, np.ones((N, 1))])
        B = Y
        if self.ridge > 0:
            A = np.vstack([A, np.hstack([np.sqrt(self.ridge) * np.eye(M), np.zeros((M, 1))])])
            B = np.vstack([Y, np.zeros((M, Y.shape[1]))])
        sol, *_ = np.linalg.lstsq(A, B, rcond=None)
        return sol[:M], sol[M]

    def _predict(self, X):
        return gaussian_design(X, self.centers_, self.spread_) @ self.coef_ + self.intercept_

    @property
    def n_parameters(self) -> int:
        """Output weights and biases, ``(M + 1) * k`` (centres and width are not fitted by least squares)."""
        self._check_fitted()
        return self.coef_.size + self.intercept_.size
