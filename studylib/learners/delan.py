"""Deep Lagrangian Network (DeLaN) for n degrees of freedom, many seeds in one module.

A network of the positions ``q`` alone gives the entries of a lower-triangular ``L(q)`` (the
off-diagonal ``l_o`` linear, the diagonal ``l_d > 0``) and a potential ``V(q) >= 0``; the forces
follow from the Euler-Lagrange equations (paper 01, section 2.3, eqs. 1, 3, 4)::

    M(q) = L(q) L(q)^T
    F    = M(q) q'' + c(q, q') + dV/dq
    c    = M'(q) q' - 1/2 d(q'^T M(q) q')/dq          (M' = dM/dt = sum_k dM/dq_k q'_k)

``c`` is the Coriolis and centripetal vector.  The paper writes it ``1/2 q'^T (dM/dq) q'``; read
literally (``c_k = 1/2 q'^T (dM/dq_k) q'``) that is not the Euler-Lagrange term: the full
expression above equals ``sum_ij Gamma_kij q'_i q'_j`` with Christoffel symbols
``Gamma_kij = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k)``, and the literal reading keeps only the
last of the three terms, with its sign flipped.  (Both give the same power ``q'^T c``, so the
energy identity ``q'^T (F - dV/dq) = d/dt (1/2 q'^T M q')`` holds for either; they differ by a
vector orthogonal to ``q'``.  On a 2R arm the literal term is plainly wrong, see the tests.)
The full expression is used here.

The derivatives ``dL/dq`` and ``dV/dq`` come **forward-mode**: every layer returns its value and
its Jacobian with respect to ``q`` (``J_z = W J_prev``, ``J_h = act'(z) * J_z``), so one pass
gives the forces, and training back-propagates through that pass once.  Weights carry a leading
seed axis (``(S, out, in)``) and every product is a batched matmul, so one module trains S seeds
together through :func:`studylib.trainer.train` (``seeds=...``); seed ``s``'s slice is initialised
from ``torch.Generator().manual_seed(s)`` exactly as a one-seed module with that seed, so a
batched run equals S one-seed runs.  :func:`autograd_terms` recomputes everything by plain
reverse-mode autograd, as the test oracle.

Output activations: the paper puts a ReLU on ``l_d`` and ``V``.  A ReLU ``l_d`` can be exactly 0
(a singular ``M``), so ``l_d = act(z) + diag_shift`` with a small positive shift (default 1e-3,
in the network's units).  Both ``l_d`` and ``V`` take ReLU (the paper) or softplus (the default
here): where a ReLU is off, its output's derivative with respect to ``q`` is 0, so a ReLU ``V``
gives no stiffness force there and no gradient to learn one.  Measured on a synthetic 2-DOF
plant (quadratic-plus-cubic springs, 2R-arm mass matrix, forces ~1.4 N RMS, 8 × 32 tanh, 10
epochs, 4 seeds): validation MAE 0.009 N with softplus on both; 0.73 N for every seed with a
ReLU ``V``; two seeds of four stuck near 0.47 N with a ReLU ``l_d``.

Units: ``q`` in rad, ``q'`` in rad/s, ``q''`` in rad/s², forces in N (as measured through the
actuators' levers); ``M`` then in N s²/rad, ``V`` in N rad.  A fixed affine map of ``q`` to the
network's input (e.g. raw angles of ~0.05 rad to [-1, 1]) is applied inside, with the chain rule
on the Jacobians, and fixed factors ``mass_scale``, ``potential_scale`` multiply ``M`` and ``V``.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from ..seeds import check_seeds
from ..trainer import TrainConfig, split_indices, train
from .base import Learner, check_X, loss_function

__all__ = ["DeLaNNet", "DeLaNRegressor", "DELAN_ACTIVATIONS", "lagrangian_terms", "autograd_terms"]


# ----------------------------------------------------------------------------- activations with derivatives


def _tanh(z):
    a = torch.tanh(z)
    return a, 1 - a * a


def _sigmoid(z):
    a = torch.sigmoid(z)
    return a, a * (1 - a)


def _softplus(z):
    return nn.functional.softplus(z), torch.sigmoid(z)


def _relu(z):
    return torch.relu(z), (z > 0).to(z.dtype)


# name -> z -> (act(z), act'(z)); the hidden activations of the paper's activation study
DELAN_ACTIVATIONS = {"softplus": _softplus, "sigmoid": _sigmoid, "relu": _relu, "tanh": _tanh}
_PLAIN = {"softplus": nn.functional.softplus, "sigmoid": torch.sigmoid, "relu": torch.relu, "tanh": torch.tanh}
OUTPUT_ACTIVATIONS = ("relu", "softplus")


def _choice(name: str, value, accepted) -> None:
    if value not in accepted:
        raise ValueError(f"unknown {name} {value!r}; accepted: {', '.join(accepted)}")


def _check_hidden(hidden) -> tuple[int, ...]:
    sizes = (hidden,) if isinstance(hidden, (int, np.integer)) else tuple(hidden)
    if not sizes:
        raise ValueError("hidden must hold at least one layer size")
    for h in sizes:
        if isinstance(h, bool) or not isinstance(h, (int, np.integer)) or h < 1:
            raise ValueError(f"hidden must be a positive int or a sequence of positive ints, got {hidden!r}")
    return tuple(int(h) for h in sizes)


def _positive(name: str, value) -> float:
    if not (isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)
            and value > 0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)


# ----------------------------------------------------------------------------- the physics layer


def lagrangian_terms(L: torch.Tensor, dL: torch.Tensor, dV: torch.Tensor, qd: torch.Tensor,
                     qdd: torch.Tensor) -> dict[str, torch.Tensor]:
    """Euler-Lagrange forces from ``L(q)``, its derivatives and ``dV/dq`` (any leading shape ``...``).

    Parameters
    ----------
    L : tensor (..., n, n)
        Lower-triangular factor, ``M = L L^T``.
    dL : tensor (..., n, n, n)
        ``dL[..., k, i, j] = d L_ij / d q_k``.
    dV : tensor (..., n)
        ``dV/dq`` (N).
    qd, qdd : tensor (..., n)
        Velocities (rad/s) and accelerations (rad/s²).

    Returns
    -------
    dict of tensors (..., n)
        ``"M_qdd"`` = M q'', ``"c"`` = M' q' - 1/2 d(q'^T M q')/dq, ``"g"`` = dV/dq, and
        ``"F"`` = their sum.
    """
    # broadcast products and sums: on (..., 2, 2) blocks they beat batched matmuls and einsum
    qq = torch.stack([qd, qdd], -2)  # (..., 2, n)
    uv = (L[..., None, :, :] * qq[..., :, :, None]).sum(-2)  # (..., 2, n): L^T q', L^T q''
    u, v = uv[..., 0, :], uv[..., 1, :]
    Ld = (dL * qd[..., :, None, None]).sum(-3)  # dL/dt = sum_k q'_k dL/dq_k
    w = (Ld * qd[..., :, None]).sum(-2)  # L'^T q'
    m_qdd = (L * v[..., None, :]).sum(-1)  # L L^T q''
    # 1/2 d(q'^T L L^T q')/dq_k = q'^T (dL/dq_k) L^T q'
    half_dT = (dL * (qd[..., :, None] * u[..., None, :])[..., None, :, :]).sum((-1, -2))
    # M' q' = L' L^T q' + L L'^T q'
    c = (Ld * u[..., None, :]).sum(-1) + (L * w[..., None, :]).sum(-1) - half_dT
    return {"M_qdd": m_qdd, "c": c, "g": dV, "F": m_qdd + c + dV}


class DeLaNNet(nn.Module):
    """The DeLaN of S seeds at once: ``forward`` maps (S, B, 3n) = [q, q', q''] to forces (S, B, n).

    Parameters
    ----------
    n_dof : int
        Degrees of freedom ``n``.
    hidden : tuple of int
        Hidden layer sizes of the network of ``q`` (paper: 8 × 32).
    activation : {"softplus", "sigmoid", "relu", "tanh"}
        Hidden activation.
    seeds : tuple of int
        One set of weights per seed; slice ``s`` is drawn from ``torch.Generator().manual_seed(seeds[s])``
        (torch's ``nn.Linear`` default: U(±1/sqrt(fan_in)) for weights and biases, layer by layer).
    q_offset, q_scale : array (n,), optional
        Network input ``x = (q - q_offset) * q_scale`` (default 0 and 1).
    diag_activation, potential_activation : {"softplus", "relu"}
        On ``l_d`` and on ``V`` (the paper: ReLU on both; see the module docstring).
    diag_shift : float
        Added to ``l_d`` so ``M`` stays positive definite (network units).
    mass_scale, potential_scale : float
        ``M = mass_scale · L L^T``, ``V = potential_scale · V_net``.
    """

    def __init__(self, n_dof: int = 2, hidden=(32,) * 8, activation: str = "tanh", seeds=(0,),
                 q_offset=None, q_scale=None, diag_activation: str = "softplus",
                 potential_activation: str = "softplus", diag_shift: float = 1e-3,
                 mass_scale: float = 1.0, potential_scale: float = 1.0):
        super().__init__()
        if isinstance(n_dof, bool) or not isinstance(n_dof, (int, np.integer)) or n_dof < 1:
            raise ValueError(f"n_dof must be a positive int, got {n_dof!r}")
        _choice("activation", activation, DELAN_ACTIVATIONS)
        _choice("diag_activation", diag_activation, OUTPUT_ACTIVATIONS)
        _choice("potential_activation", potential_activation, OUTPUT_ACTIVATIONS)
        n = self.n_dof = int(n_dof)
        self.hidden = _check_hidden(hidden)
        self.seeds = check_seeds(seeds)
        self.activation = activation
        self.diag_activation, self.potential_activation = diag_activation, potential_activation
        if not (diag_shift >= 0 and math.isfinite(diag_shift)):
            raise ValueError(f"diag_shift must be a finite number >= 0, got {diag_shift!r}")
        if diag_activation == "relu" and diag_shift == 0:
            raise ValueError("a ReLU l_d needs diag_shift > 0, or M can be singular")
        self.diag_shift = float(diag_shift)
        self.mass_scale = _positive("mass_scale", mass_scale)
        self.potential_scale = _positive("potential_scale", potential_scale)
        self.n_off = n * (n - 1) // 2
        sizes = (n, *self.hidden, self.n_off + n + 1)  # outputs: l_o, l_d, V
        per_seed = []
        for s in self.seeds:
            gen = torch.Generator().manual_seed(s)
            layer = []
            for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
                bound = 1 / math.sqrt(fan_in)
                w = (torch.rand(fan_out, fan_in, generator=gen, dtype=torch.float64) * 2 - 1) * bound
                b = (torch.rand(fan_out, generator=gen, dtype=torch.float64) * 2 - 1) * bound
                layer.append((w, b))
            per_seed.append(layer)
        # stored transposed: W^T (S, in, out), b (S, 1, out), so x @ W^T is one baddbmm
        self.weights = nn.ParameterList(
            [nn.Parameter(torch.stack([ps[i][0].T for ps in per_seed]).float().contiguous())
             for i in range(len(sizes) - 1)])
        self.biases = nn.ParameterList(
            [nn.Parameter(torch.stack([ps[i][1][None] for ps in per_seed]).float())
             for i in range(len(sizes) - 1)])
        off = torch.zeros(n) if q_offset is None else torch.as_tensor(np.asarray(q_offset, float)).float()
        scale = torch.ones(n) if q_scale is None else torch.as_tensor(np.asarray(q_scale, float)).float()
        if off.shape != (n,) or scale.shape != (n,) or not torch.all(torch.isfinite(off)) \
                or not torch.all((scale > 0) & torch.isfinite(scale)):
            raise ValueError(f"q_offset and q_scale must be finite arrays of shape ({n},), q_scale > 0")
        self.register_buffer("q_offset", off)
        self.register_buffer("q_scale", scale)
        # vec(L) = [l_o, l_d] @ assembly: row-major strictly-lower entries, then the diagonal
        rows, cols = torch.tril_indices(n, n, -1)
        assembly = torch.zeros(self.n_off + n, n * n)
        assembly[torch.arange(self.n_off), rows * n + cols] = 1
        assembly[self.n_off + torch.arange(n), torch.arange(n) * (n + 1)] = 1
        self.register_buffer("assembly", assembly)

    @property
    def n_seeds(self) -> int:
        return len(self.seeds)

    def _params(self, index):
        if index is None:
            return list(self.weights), list(self.biases)
        sl = slice(index, index + 1)
        return [w[sl] for w in self.weights], [b[sl] for b in self.biases]

    def _q_input(self, q: torch.Tensor, n_seeds: int) -> torch.Tensor:
        x = (q - self.q_offset) * self.q_scale
        return x.expand(n_seeds, *x.shape[-2:]) if x.ndim == 2 else x

    def network(self, q: torch.Tensor, index: int | None = None):
        """Network outputs and their Jacobians w.r.t. ``q``, forward-mode.

        Parameters
        ----------
        q : tensor (S, B, n) or (B, n)
            Positions (rad); a 2-D ``q`` is shared by all seeds.
        index : int, optional
            Only this seed (position in ``seeds``); ``S`` is then 1.

        Returns
        -------
        out : tensor (S, B, n_off + n + 1)
            ``[l_o, l_d, V]`` after the output activations (network units, before the scales).
        jac : tensor (S, B, n, n_off + n + 1)
            ``jac[..., k, j] = d out_j / d q_k``.
        """
        ws, bs = self._params(index)
        act = DELAN_ACTIVATIONS[self.activation]
        x = self._q_input(q, ws[0].shape[0])
        # Jacobians are kept as (S, n, B, h): the broadcast of act'(z) (S, 1, B, h) over the n
        # axis is then an outer one, cheaper than over an inner axis (the multiplies ran ~30%
        # faster at B = 512)
        # first layer: dz/dq = diag(q_scale) W^T, the same for every sample
        z = torch.baddbmm(bs[0], x, ws[0])
        h, d = act(z)
        jac = d[:, None] * (self.q_scale[:, None] * ws[0])[:, :, None, :]  # (S, n, B, h)
        S, n, B = jac.shape[0], jac.shape[1], jac.shape[2]
        for w, b in zip(ws[1:-1], bs[1:-1]):
            z = torch.baddbmm(b, h, w)
            jz = torch.bmm(jac.reshape(S, n * B, -1), w).reshape(S, n, B, -1)
            h, d = act(z)
            jac = d[:, None] * jz
        z = torch.baddbmm(bs[-1], h, ws[-1])
        jz = torch.bmm(jac.reshape(S, n * B, -1), ws[-1]).reshape(S, n, B, -1)
        k = self.n_off
        ld, dld = DELAN_ACTIVATIONS[self.diag_activation](z[..., k:k + n])
        V, dV = DELAN_ACTIVATIONS[self.potential_activation](z[..., -1:])
        out = torch.cat([z[..., :k], ld + self.diag_shift, V], dim=-1)
        jac = torch.cat([jz[..., :k], dld[:, None] * jz[..., k:k + n], dV[:, None] * jz[..., -1:]], dim=-1)
        return out, jac.transpose(1, 2)

    def terms(self, q: torch.Tensor, qd: torch.Tensor, qdd: torch.Tensor,
              index: int | None = None) -> dict[str, torch.Tensor]:
        """Every piece of the model at (q, q', q''), each (S, B, ...).

        Returns
        -------
        dict
            ``"F"``, ``"M_qdd"``, ``"c"``, ``"g"`` (S, B, n) in N (see :func:`lagrangian_terms`),
            ``"L"``, ``"M"`` (S, B, n, n) and ``"V"`` (S, B) with the scales applied.
        """
        out, jac = self.network(q, index)
        L, dL = self._factor(out, jac)
        S = out.shape[0]
        qd, qdd = (t.expand(S, *t.shape[-2:]) if t.ndim == 2 else t for t in (qd, qdd))
        ps = self.potential_scale
        parts = lagrangian_terms(L, dL, ps * jac[..., -1], qd, qdd)
        parts.update(L=L, M=L @ L.transpose(-1, -2), V=ps * out[..., -1])
        return parts

    def forward(self, X: torch.Tensor) -> torch.Tensor:
        """Forces (S, B, n) in N for ``X = [q, q', q'']`` of shape (S, B, 3n) or (B, 3n)."""
        n = self.n_dof
        if X.shape[-1] != 3 * n:
            raise ValueError(f"X must have 3 n = {3 * n} columns [q, qd, qdd], got {X.shape[-1]}")
        out, jac = self.network(X[..., :n])
        L, dL = self._factor(out, jac)
        S = out.shape[0]
        qd, qdd = (X[..., n:2 * n], X[..., 2 * n:])
        if X.ndim == 2:
            qd, qdd = qd.expand(S, *qd.shape), qdd.expand(S, *qdd.shape)
        return lagrangian_terms(L, dL, self.potential_scale * jac[..., -1], qd, qdd)["F"]

    def _factor(self, out, jac):
        n, k = self.n_dof, self.n_off
        ms = math.sqrt(self.mass_scale)
        L = (out[..., :k + n] @ self.assembly).unflatten(-1, (n, n))
        dL = (jac[..., :k + n] @ self.assembly).unflatten(-1, (n, n))
        return (L, dL) if ms == 1 else (ms * L, ms * dL)

    def values(self, q: torch.Tensor, index: int | None = None) -> torch.Tensor:
        """The network outputs ``[l_o, l_d, V]`` (S, B, n_off + n + 1) by a plain forward pass
        (no Jacobians); :func:`autograd_terms` differentiates this."""
        ws, bs = self._params(index)
        act = _PLAIN[self.activation]
        h = self._q_input(q, ws[0].shape[0])
        for w, b in zip(ws[:-1], bs[:-1]):
            h = act(torch.baddbmm(b, h, w))
        z = torch.baddbmm(bs[-1], h, ws[-1])
        k, n = self.n_off, self.n_dof
        ld = _PLAIN[self.diag_activation](z[..., k:k + n]) + self.diag_shift
        return torch.cat([z[..., :k], ld, _PLAIN[self.potential_activation](z[..., -1:])], dim=-1)


def autograd_terms(net: DeLaNNet, q: torch.Tensor, qd: torch.Tensor, qdd: torch.Tensor,
                   index: int = 0) -> dict[str, torch.Tensor]:
    """The test oracle: :meth:`DeLaNNet.terms` of one seed recomputed by reverse-mode autograd.

    ``L`` and ``V`` come from :meth:`DeLaNNet.values` (a plain forward pass); ``M = L L^T`` is
    built by indexing; ``M' q'``, ``d(q'^T M q')/dq`` and ``dV/dq`` are autograd derivatives
    (``torch.autograd.grad`` per output entry), with no forward-mode Jacobian and no
    :func:`lagrangian_terms` in the way.  Slow; for tests.

    Parameters
    ----------
    q, qd, qdd : tensor (B, n)
    index : int
        Seed position in ``net.seeds``.

    Returns
    -------
    dict of tensors
        ``"F"``, ``"M_qdd"``, ``"c"``, ``"g"`` (B, n); ``"M"`` (B, n, n); ``"V"`` (B,).
    """
    n, k = net.n_dof, net.n_off
    q = q.detach().clone().requires_grad_(True)
    out = net.values(q, index)[0]  # (B, k + n + 1)
    rows, cols = torch.tril_indices(n, n, -1)
    L = torch.zeros(q.shape[0], n, n, dtype=q.dtype)
    L[:, rows, cols] = out[:, :k]
    L[:, torch.arange(n), torch.arange(n)] = out[:, k:k + n]
    M = net.mass_scale * L @ L.transpose(1, 2)
    V = net.potential_scale * out[:, -1]
    g = torch.autograd.grad(V.sum(), q, create_graph=True)[0]
    # dM/dq_k: one grad call per entry of M; grads[i][j] is (B, n) over k
    grads = [[torch.autograd.grad(M[:, i, j].sum(), q, retain_graph=True)[0] for j in range(n)] for i in range(n)]
    dM = torch.stack([torch.stack([torch.stack([grads[i][j][:, kk] for j in range(n)], -1) for i in range(n)], -2)
                      for kk in range(n)], 1)  # (B, k, i, j)
    Md = torch.einsum("bk,bkij->bij", qd, dM)
    kinetic2 = torch.einsum("bi,bij,bj->b", qd, M, qd)
    dT2 = torch.autograd.grad(kinetic2.sum(), q, retain_graph=True)[0]
    m_qdd = torch.einsum("bij,bj->bi", M, qdd)
    c = torch.einsum("bij,bj->bi", Md, qd) - 0.5 * dT2
    return {"F": (m_qdd + c + g).detach(), "M_qdd": m_qdd.detach(), "c": c.detach(), "g": g.detach(),
            "M": M.detach(), "V": V.detach()}


# ----------------------------------------------------------------------------- fit / predict


class DeLaNRegressor(Learner):
    """DeLaN inverse-dynamics regressor: ``X = [q, q', q'']`` (N, 3n) to forces ``y`` (N, n) in N.

    All ``seeds`` train together in one :class:`DeLaNNet` through the one trainer
    (:func:`studylib.trainer.train` with ``seeds=``); the same numbers as one seed at a time.

    Parameters
    ----------
    n_dof : int
        Degrees of freedom ``n``.
    hidden : tuple of int
        Hidden layers of the network of ``q`` (paper: 8 × 32).
    activation : {"softplus", "sigmoid", "relu", "tanh"}
        Hidden activation (paper's choice: tanh).
    seeds : tuple of int
        Seeds of the weight initialisation and of each seed's shuffling (paper: 10).
    config : TrainConfig, optional
        Optimisation (default ``TrainConfig()``); section 3.3 is
        ``TrainConfig(epochs=60, batch_size=32, lr_schedule=((0, 1e-3), (40, 1e-4), (50, 1e-5)))``.
        Its ``seed`` is replaced by each of ``seeds`` for the shuffles; without ``X_val`` the
        validation part (``config.val_fraction``) is drawn once with ``config.seed`` and shared by
        all seeds, so their validation MAEs compare.
    loss : {"mse", "mae"}
        Training loss on the forces (paper: MSE).
    q_scaling : {"minmax", "standard", None}
        Fixed affine map of ``q`` into the network, fitted on the training ``q``: to [-1, 1],
        z-scored, or none.  Forces and ``q'``, ``q''`` are never scaled.
    diag_activation, potential_activation : {"softplus", "relu"}
        On ``l_d`` and on ``V``.  The paper says ReLU on both; the default is softplus on both
        (see the module docstring for why).
    diag_shift : float
        Added to ``l_d`` (keeps ``M`` positive definite).
    mass_scale, potential_scale : float
        Fixed factors on ``M`` (N s²/rad) and ``V`` (N rad), to start the network near the
        plant's magnitudes.

    Attributes
    ----------
    model_ : DeLaNNet
        Trained, all seeds, best-validation weights per seed, eval mode.
    histories_ : list of History
        One per seed (losses in N² for MSE).
    train_mae_, val_mae_ : ndarray (S,)
        Mean absolute force error (N) per seed on the training and validation parts.
    train_mae_dof_, val_mae_dof_ : ndarray (S, n)
        The same per force component.
    best_index_, best_seed_ : int
        Position in ``seeds`` and value of the seed with the smallest ``val_mae_``.
    """

    scale_X = False
    scale_y = False

    def __init__(self, n_dof: int = 2, hidden=(32,) * 8, activation: str = "tanh", seeds=tuple(range(10)),
                 config: TrainConfig | None = None, loss: str = "mse", q_scaling: str | None = "minmax",
                 diag_activation: str = "softplus", potential_activation: str = "softplus",
                 diag_shift: float = 1e-3, mass_scale: float = 1.0, potential_scale: float = 1.0):
        self.n_dof = n_dof
        self.hidden = hidden
        self.activation = activation
        self.seeds = seeds
        self.config = config
        self.loss = loss
        self.q_scaling = q_scaling
        self.diag_activation = diag_activation
        self.potential_activation = potential_activation
        self.diag_shift = diag_shift
        self.mass_scale = mass_scale
        self.potential_scale = potential_scale

    def _make_x_scaler(self):
        return None

    def _make_y_scaler(self):
        return None

    def _q_map(self, q: np.ndarray):
        if self.q_scaling is None:
            return None, None
        if self.q_scaling == "minmax":
            lo, hi = q.min(0), q.max(0)
            span = np.where(hi > lo, hi - lo, 1.0)
            return (hi + lo) / 2, 2 / span
        if self.q_scaling == "standard":
            sd = q.std(0)
            return q.mean(0), 1 / np.where(sd > 0, sd, 1.0)
        raise ValueError(f"unknown q_scaling {self.q_scaling!r}; accepted: 'minmax', 'standard', None")

    def _fit(self, X, Y, X_val, Y_val):
        n = self.n_dof
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n_dof must be a positive int, got {n!r}")
        if X.shape[1] != 3 * n or Y.shape[1] != n:
            raise ValueError(f"X must be (N, {3 * n}) = [q, qd, qdd] and y (N, {n}); got {X.shape}, {Y.shape}")
        loss_fn = loss_function(self.loss)
        config = TrainConfig() if self.config is None else self.config
        if X_val is None:
            if config.val_fraction > 0:
                fit_idx, val_idx = split_indices(len(X), (1 - config.val_fraction, config.val_fraction), config.seed)
                if len(fit_idx) == 0 or len(val_idx) == 0:
                    raise ValueError(f"val_fraction={config.val_fraction} leaves an empty part of {len(X)} samples")
                X, Y, X_val, Y_val = X[fit_idx], Y[fit_idx], X[val_idx], Y[val_idx]
            else:
                X_val, Y_val = X, Y
        seeds = check_seeds(self.seeds)
        offset, scale = self._q_map(X[:, :n])
        self.model_ = DeLaNNet(n, self.hidden, self.activation, seeds, offset, scale, self.diag_activation,
                               self.potential_activation,
                               self.diag_shift, self.mass_scale, self.potential_scale)
        self.histories_ = train(self.model_, X, Y, config, X_val, Y_val,
                                loss_fn=None if self.loss == "mse" else loss_fn, seeds=seeds)
        self.model_.eval()
        self.seeds_ = seeds
        tr, va = self._errors(X, Y), self._errors(X_val, Y_val)
        self.train_mae_dof_, self.val_mae_dof_ = tr, va
        self.train_mae_, self.val_mae_ = tr.mean(1), va.mean(1)
        self.best_index_ = int(np.argmin(self.val_mae_))
        self.best_seed_ = seeds[self.best_index_]

    def _fitted_module(self):
        # q_offset and q_scale are buffers: the stored state_dict brings the fitted ones back
        return DeLaNNet(self.n_dof, self.hidden, self.activation, self.seeds_, None, None, self.diag_activation,
                        self.potential_activation, self.diag_shift, self.mass_scale, self.potential_scale)

    def _errors(self, X, Y) -> np.ndarray:
        """Mean absolute error (S, n) of every seed."""
        total = np.zeros((len(self.seeds_), self.n_dof))
        for a in range(0, len(X), _CHUNK):
            F = self._forces(X[a:a + _CHUNK], None)
            total += np.abs(F - Y[None, a:a + _CHUNK]).sum(1)
        return total / len(X)

    @torch.no_grad()
    def _forces(self, X: np.ndarray, index: int | None) -> np.ndarray:
        n = self.n_dof
        t = torch.as_tensor(X, dtype=torch.float32)
        return self.model_.terms(t[:, :n], t[:, n:2 * n], t[:, 2 * n:], index)["F"].double().numpy()

    def _index(self, seed) -> int:
        self._check_fitted()
        if seed is None:
            return self.best_index_
        if seed not in self.seeds_:
            raise ValueError(f"seed {seed!r} was not trained; trained seeds: {self.seeds_}")
        return self.seeds_.index(seed)

    @torch.no_grad()
    def _chunked(self, fn, N: int) -> dict[str, np.ndarray]:
        parts = [fn(slice(a, a + _CHUNK)) for a in range(0, N, _CHUNK)]
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}

    def parts(self, X, seed=None) -> dict[str, np.ndarray]:
        """The force's pieces for ``X = [q, q', q'']`` (N, 3n) with one seed (default the best).

        Returns
        -------
        dict of ndarray (N, n), N
            ``"M_qdd"`` (M q''), ``"c"`` (Coriolis/centripetal), ``"g"`` (dV/dq) and ``"F"``.
        """
        k = self._index(seed)
        X = check_X(X, "X", self.n_features_in_)
        n = self.n_dof
        t = torch.as_tensor(X, dtype=torch.float32)

        def one(sl):
            p = self.model_.terms(t[sl, :n], t[sl, n:2 * n], t[sl, 2 * n:], k)
            return {name: p[name][0].double().numpy() for name in ("M_qdd", "c", "g", "F")}

        return self._chunked(one, len(X))

    def predict(self, X, seed=None) -> np.ndarray:
        """Forces (N, n) in N with one seed (default the best: smallest validation MAE)."""
        return self.parts(X, seed)["F"]

    def predict_all(self, X) -> np.ndarray:
        """Forces (S, N, n) of every seed."""
        self._check_fitted()
        X = check_X(X, "X", self.n_features_in_)
        return np.concatenate([self._forces(X[a:a + _CHUNK], None) for a in range(0, len(X), _CHUNK)], axis=1)

    def _q_terms(self, q, seed, names):
        k = self._index(seed)
        q = check_X(q, "q", self.n_dof)
        t = torch.as_tensor(q, dtype=torch.float32)
        z = torch.zeros_like(t)
        return self._chunked(lambda sl: {m: self.model_.terms(t[sl], z[sl], z[sl], k)[m][0].double().numpy()
                                         for m in names}, len(q))

    def mass_matrix(self, q, seed=None) -> np.ndarray:
        """``M(q)`` (N, n, n) in N s²/rad for positions ``q`` (N, n) in rad."""
        return self._q_terms(q, seed, ("M",))["M"]

    def potential(self, q, seed=None) -> np.ndarray:
        """``V(q)`` (N,) in N rad (the network's V: defined up to the constant the data cannot see)."""
        return self._q_terms(q, seed, ("V",))["V"]

    @property
    def n_parameters(self) -> int:
        """Trainable weights and biases of ONE seed's network."""
        self._check_fitted()
        return sum(p[0].numel() for p in self.model_.parameters())


_CHUNK = 8192
