"""The compiled (numba) epoch of minibatch Adam for a plain fully connected network: the inner loop
of :func:`studylib.trainer.train` with ``TrainConfig(backend="numba")``.

At batch 32 the studies' small MLPs are bound by torch's per-operation cost, not by arithmetic
(``benchmarks/results/small_mlp.md``: 34-40x). The trainer keeps everything else (data, seeding,
shuffling, validation, schedule, early stopping, best-weight restore); this module holds only the
epoch: the network's weights packed in one float32 vector ``theta`` (layer by
layer, each ``W`` (n_in, n_out) row-major, then its ``b``), the layer sizes in ``sizes``, hidden
activation ``act`` (0 ReLU, 1 tanh, 2 LeakyReLU with ``slope``), linear output, and the loss
``loss`` (0 mean squared error, 1 mean absolute error), both averaged over the batch and the
outputs as ``torch.nn.functional.mse_loss`` / ``l1_loss`` do. Adam is PyTorch's (bias-corrected,
``eps`` added to the root of the second moment's estimate).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

RELU, TANH, LEAKY, SIGMOID, SOFTPLUS = 0, 1, 2, 3, 4
MSE, MAE = 0, 1


def n_params(sizes) -> int:
    return int(sum(a * b + b for a, b in zip(sizes[:-1], sizes[1:])))


@nb.njit(cache=True)
def _act(z, act, slope):
    if act == RELU:
        return z if z > 0.0 else 0.0
    if act == TANH:
        return math.tanh(z)
    if act == SIGMOID:
        return 1.0 / (1.0 + math.exp(-z))
    if act == SOFTPLUS:  # torch's: beta 1, linear above the threshold 20
        return z if z > 20.0 else math.log1p(math.exp(z))
    return z if z > 0.0 else slope * z


@nb.njit(cache=True)
def _dact(a, z, act, slope):
    if act == RELU:
        return 1.0 if z > 0.0 else 0.0
    if act == TANH:
        return 1.0 - a * a
    if act == SIGMOID:
        return a * (1.0 - a)
    if act == SOFTPLUS:
        return 1.0 if z > 20.0 else 1.0 / (1.0 + math.exp(-z))
    return 1.0 if z > 0.0 else slope


@nb.njit(cache=True)
def adam_epoch(X, Y, perm, theta, m, v, step, lr, batch, sizes, act, slope, loss, beta1, beta2, eps):
    """One epoch over ``perm`` in batches of ``batch`` (the last one may be short); updates
    ``theta``, ``m``, ``v`` in place and returns (the new step count, the sample-weighted mean loss).
    Each layer's batch product is one ``np.dot`` (BLAS), the rest plain loops."""
    L = len(sizes) - 1
    woff = np.zeros(L + 1, np.int64)            # layer l's W starts at woff[l], its b at woff[l] + in·out
    aoff = np.zeros(L + 2, np.int64)            # layer l's activations (batch, sizes[l]) in one flat buffer
    for l in range(L):
        woff[l + 1] = woff[l] + sizes[l] * sizes[l + 1] + sizes[l + 1]
    for l in range(L + 1):
        aoff[l + 1] = aoff[l] + batch * sizes[l]
    Abuf = np.zeros(aoff[L + 1], np.float32)
    Zbuf = np.zeros(aoff[L + 1], np.float32)
    G = np.zeros_like(theta)
    n_out = sizes[L]
    N = len(perm)
    total = 0.0
    for start in range(0, N, batch):
        n = min(batch, N - start)
        A0 = Abuf[aoff[0]:aoff[0] + n * sizes[0]].reshape((n, sizes[0]))
        for i in range(n):
            A0[i, :] = X[perm[start + i], :]
        for l in range(L):
            a_in = Abuf[aoff[l]:aoff[l] + n * sizes[l]].reshape((n, sizes[l]))
            W = theta[woff[l]:woff[l] + sizes[l] * sizes[l + 1]].reshape((sizes[l], sizes[l + 1]))
            b = theta[woff[l] + sizes[l] * sizes[l + 1]:woff[l + 1]]
            z = Zbuf[aoff[l + 1]:aoff[l + 1] + n * sizes[l + 1]].reshape((n, sizes[l + 1]))
            a_out = Abuf[aoff[l + 1]:aoff[l + 1] + n * sizes[l + 1]].reshape((n, sizes[l + 1]))
            # np.dot reaches BLAS only for arrays numba knows to be contiguous; views of the flat
            # buffers are typed as any-layout, and its fallback is ~50x slower on a 100 x 100 layer
            z[:, :] = np.dot(np.ascontiguousarray(a_in), np.ascontiguousarray(W))
            for i in range(n):
                for j in range(sizes[l + 1]):
                    zz = z[i, j] + b[j]
                    z[i, j] = zz
                    a_out[i, j] = zz if l == L - 1 else _act(zz, act, slope)
        scale = 1.0 / (n * n_out)
        out = Abuf[aoff[L]:aoff[L] + n * n_out].reshape((n, n_out))
        D = np.empty((n, n_out), np.float32)
        batch_loss = 0.0
        for i in range(n):
            r = perm[start + i]
            for j in range(n_out):
                e = out[i, j] - Y[r, j]
                if loss == MSE:
                    batch_loss += e * e
                    D[i, j] = 2.0 * e * scale
                else:
                    batch_loss += abs(e)
                    D[i, j] = (1.0 if e > 0 else (-1.0 if e < 0 else 0.0)) * scale
        total += batch_loss * scale * n
        for l in range(L - 1, -1, -1):
            a_in = Abuf[aoff[l]:aoff[l] + n * sizes[l]].reshape((n, sizes[l]))
            W = theta[woff[l]:woff[l] + sizes[l] * sizes[l + 1]].reshape((sizes[l], sizes[l + 1]))
            gW = G[woff[l]:woff[l] + sizes[l] * sizes[l + 1]].reshape((sizes[l], sizes[l + 1]))
            gb = G[woff[l] + sizes[l] * sizes[l + 1]:woff[l + 1]]
            gW[:, :] = np.dot(np.ascontiguousarray(a_in.T), D)
            for j in range(sizes[l + 1]):
                acc = 0.0
                for i in range(n):
                    acc += D[i, j]
                gb[j] = acc
            if l > 0:
                Dn = np.dot(D, np.ascontiguousarray(W.T))
                z_in = Zbuf[aoff[l]:aoff[l] + n * sizes[l]].reshape((n, sizes[l]))
                for i in range(n):
                    for k in range(sizes[l]):
                        Dn[i, k] *= _dact(a_in[i, k], z_in[i, k], act, slope)
                D = Dn
        step += 1
        c1 = 1.0 - beta1 ** step
        c2 = 1.0 - beta2 ** step
        for q in range(theta.size):
            g = G[q]
            m[q] = beta1 * m[q] + (1.0 - beta1) * g
            v[q] = beta2 * v[q] + (1.0 - beta2) * g * g
            theta[q] -= lr / c1 * m[q] / (math.sqrt(v[q] / c2) + eps)
    return step, total / N


@nb.njit(cache=True)
def mean_loss(X, Y, theta, sizes, act, slope, loss, block=1024):
    """The loss of the whole set (X, Y) (the mean over samples and outputs, as torch's
    ``mse_loss`` / ``l1_loss``) under the packed weights ``theta``: the validation pass."""
    L = len(sizes) - 1
    woff = np.zeros(L + 1, np.int64)
    for l in range(L):
        woff[l + 1] = woff[l] + sizes[l] * sizes[l + 1] + sizes[l + 1]
    N, n_out = X.shape[0], sizes[L]
    total = 0.0
    for start in range(0, N, block):
        a = np.ascontiguousarray(X[start:min(N, start + block)])
        for l in range(L):
            W = np.ascontiguousarray(theta[woff[l]:woff[l] + sizes[l] * sizes[l + 1]].reshape((sizes[l], sizes[l + 1])))
            b = theta[woff[l] + sizes[l] * sizes[l + 1]:woff[l + 1]]
            z = np.dot(a, W)
            for i in range(z.shape[0]):
                for j in range(z.shape[1]):
                    zz = z[i, j] + b[j]
                    z[i, j] = zz if l == L - 1 else _act(zz, act, slope)
            a = z
        for i in range(a.shape[0]):
            for j in range(n_out):
                e = a[i, j] - Y[start + i, j]
                total += e * e if loss == MSE else abs(e)
    return total / (N * n_out)


# -- the trainer's view of a torch MLP ------------------------------------------------------------
def loss_kind(loss_fn) -> int:
    """The kernel's code of a training loss: ``None`` or mean squared error → :data:`MSE`, mean
    absolute error → :data:`MAE` (``torch.nn.functional.mse_loss`` / ``l1_loss``, or any callable
    whose ``kernel_loss`` attribute says "mse" or "mae"); anything else → ValueError."""
    import torch.nn.functional as F

    if loss_fn is None or loss_fn is F.mse_loss or getattr(loss_fn, "kernel_loss", None) == "mse":
        return MSE
    if loss_fn is F.l1_loss or getattr(loss_fn, "kernel_loss", None) == "mae":
        return MAE
    raise ValueError(f"the numba backend trains mean squared or mean absolute error only, got loss_fn={loss_fn!r}")


def _layers(model):
    """(sizes, act, slope, [(W (in, out), b (out,)) as torch tensors a layer, of seed s] a seed) of
    a plain MLP: an ``nn.Sequential`` of Linear layers with one ReLU / Tanh / LeakyReLU / Sigmoid /
    Softplus between each, or a :class:`studylib.learners.mlp.SeedBatchedMLP` of those activations."""
    from torch import nn

    acts = {"relu": RELU, "tanh": TANH, "leaky_relu": LEAKY, "sigmoid": SIGMOID, "softplus": SOFTPLUS}
    if hasattr(model, "weights") and hasattr(model, "biases") and hasattr(model, "activation"):  # SeedBatchedMLP
        if model.activation not in acts:
            raise ValueError(f"the numba backend has no {model.activation!r} activation ({', '.join(acts)})")
        Ws, bs = list(model.weights), list(model.biases)
        sizes = [Ws[0].shape[1]] + [W.shape[2] for W in Ws]
        per_seed = [[(W[s], b[s, 0]) for W, b in zip(Ws, bs)] for s in range(Ws[0].shape[0])]
        return sizes, acts[model.activation], float(model.negative_slope), per_seed
    if not isinstance(model, nn.Sequential):
        raise ValueError(f"the numba backend trains plain MLPs (nn.Sequential or SeedBatchedMLP), got {type(model).__name__}")
    mods = list(model)
    linears, act, slope = mods[0::2], None, 0.0
    if not all(isinstance(m, nn.Linear) for m in linears) or len(mods) % 2 == 0:
        raise ValueError("the numba backend needs Linear, activation, Linear, ..., Linear")
    for m in mods[1::2]:
        kind = {nn.ReLU: RELU, nn.Tanh: TANH, nn.LeakyReLU: LEAKY, nn.Sigmoid: SIGMOID, nn.Softplus: SOFTPLUS}.get(type(m))
        if isinstance(m, nn.Softplus) and (m.beta != 1 or m.threshold != 20):
            kind = None
        if kind is None or (act is not None and kind != act):
            raise ValueError(f"the numba backend needs one activation of ReLU, Tanh, LeakyReLU, Sigmoid or "
                             f"Softplus (beta 1, threshold 20), got {m!r}")
        act, slope = kind, float(getattr(m, "negative_slope", 0.0))
    sizes = [linears[0].in_features] + [m.out_features for m in linears]
    return sizes, RELU if act is None else act, slope, [[(m.weight.T, m.bias) for m in linears]]


class KernelMLP:
    """A torch MLP's weights (one or S seeds) packed for :func:`adam_epoch`, with their Adam state.

    ``epoch(X, Y, perms, lr, batch)`` runs one epoch a seed (``X``, ``Y`` (S, N, ...) float32
    arrays, ``perms`` one permutation a seed) and returns each seed's sample-weighted mean loss;
    ``val_losses(X, Y)`` each seed's loss on a whole set; ``snapshot(s)`` / ``restore(s, state)``
    copy seed ``s``'s packed weights out and back (the trainer's best-epoch bookkeeping), and
    ``write_back()`` puts the packed weights into the torch model's parameters, once, at the end."""

    def __init__(self, model, loss_fn, betas=(0.9, 0.999), eps: float = 1e-8):
        self.model = model
        sizes, self.act, self.slope, layers = _layers(model)
        self.sizes = np.asarray(sizes, dtype=np.int64)
        self.loss = loss_kind(loss_fn)
        self.beta1, self.beta2, self.eps = float(betas[0]), float(betas[1]), float(eps)
        self.theta = [np.concatenate([np.concatenate([W.detach().numpy().ravel(), b.detach().numpy().ravel()])
                                      for W, b in seed]).astype(np.float32) for seed in layers]
        self.m = [np.zeros_like(t) for t in self.theta]
        self.v = [np.zeros_like(t) for t in self.theta]
        self.steps = [0] * len(self.theta)

    def epoch(self, X, Y, perms, lr: float, batch: int) -> list[float]:
        from threadpoolctl import threadpool_limits

        out = []
        with threadpool_limits(limits=1):  # one BLAS thread: the kernel's products are small
            for s, perm in enumerate(perms):
                self.steps[s], loss = adam_epoch(X[s], Y[s], perm, self.theta[s], self.m[s], self.v[s], self.steps[s],
                                                 float(lr), int(batch), self.sizes, self.act, self.slope, self.loss,
                                                 self.beta1, self.beta2, self.eps)
                out.append(float(loss))
        return out

    def val_losses(self, X, Y) -> list[float]:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1):
            return [float(mean_loss(X[s], Y[s], self.theta[s], self.sizes, self.act, self.slope, self.loss))
                    for s in range(len(self.theta))]

    def snapshot(self, s: int) -> np.ndarray:
        return self.theta[s].copy()

    def restore(self, s: int, state: np.ndarray) -> None:
        self.theta[s][:] = state

    def write_back(self) -> None:
        import torch

        _, _, _, layers = _layers(self.model)
        with torch.no_grad():
            for theta, seed in zip(self.theta, layers):
                off = 0
                for W, b in seed:
                    k = W.numel()
                    W.copy_(torch.from_numpy(theta[off:off + k].reshape(tuple(W.shape))))
                    off += k
                    b.copy_(torch.from_numpy(theta[off:off + b.numel()]))
                    off += b.numel()
