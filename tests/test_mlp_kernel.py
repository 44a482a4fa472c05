"""The compiled MLP epoch (work in progress, issue 15) against the same epoch in torch."""

import numpy as np
import pytest
import torch

from studylib import mlp_kernel as mc

ACTS = {mc.RELU: torch.nn.ReLU, mc.TANH: torch.nn.Tanh, mc.LEAKY: lambda: torch.nn.LeakyReLU(0.1),
        mc.SIGMOID: torch.nn.Sigmoid, mc.SOFTPLUS: torch.nn.Softplus}


def _torch_net(sizes, act):
    layers = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers.append(torch.nn.Linear(a, b))
        if i < len(sizes) - 2:
            layers.append(ACTS[act]())
    return torch.nn.Sequential(*layers)


def _pack(net):
    return np.concatenate([np.concatenate([lin.weight.detach().numpy().T.ravel(), lin.bias.detach().numpy()])
                           for lin in net if isinstance(lin, torch.nn.Linear)]).astype(np.float32)


@pytest.mark.parametrize("act", [mc.RELU, mc.TANH, mc.LEAKY, mc.SIGMOID, mc.SOFTPLUS])
@pytest.mark.parametrize("loss", [mc.MSE, mc.MAE])
def test_an_epoch_ends_where_torchs_does(act, loss):
    torch.manual_seed(0)
    sizes = np.array([5, 16, 12, 3], dtype=np.int64)
    rng = np.random.default_rng(1)
    X = rng.standard_normal((203, 5)).astype(np.float32)   # 203 = 6 batches of 32 and one of 11
    Y = rng.standard_normal((203, 3)).astype(np.float32)
    if loss == mc.MAE:  # residuals far from 0: MAE's gradient is their sign, which rounding could flip near 0
        Y += 3.0
    perm = rng.permutation(203)
    net = _torch_net(sizes, act)
    theta = _pack(net)
    m, v = np.zeros_like(theta), np.zeros_like(theta)
    step, mean_loss = mc.adam_epoch(X, Y, perm, theta, m, v, 0, 1e-2, 32, sizes, act, 0.1, loss, 0.9, 0.999, 1e-8)
    opt = torch.optim.Adam(net.parameters(), 1e-2)
    fn = torch.nn.functional.mse_loss if loss == mc.MSE else torch.nn.functional.l1_loss
    Xt, Yt, total = torch.tensor(X), torch.tensor(Y), 0.0
    for s in range(0, 203, 32):
        idx = torch.tensor(perm[s:s + 32])
        opt.zero_grad()
        out = fn(net(Xt[idx]), Yt[idx])
        out.backward()
        opt.step()
        total += out.item() * len(idx)
    assert step == 7 and theta.size == mc.n_params(sizes)
    np.testing.assert_allclose(theta, _pack(net), atol=2e-5, rtol=0)
    assert mean_loss == pytest.approx(total / 203, rel=1e-4)
