"""The trainer's numba backend (issue 15) against its torch backend: the same training, cell for cell."""

import numpy as np
import pytest
import torch

from studylib.learners.base import loss_function
from studylib.learners.mlp import SeedBatchedMLP, build_mlp
from studylib.trainer import TrainConfig, set_seed, train


def _data(n=300, n_in=5, n_out=3, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, n_in)).astype(np.float32)
    W = rng.standard_normal((n_in, n_out))
    y = (np.tanh(X @ W) + 0.1 * rng.standard_normal((n, n_out))).astype(np.float32)
    return X, y


def _twins(make):
    set_seed(3)
    a = make()
    set_seed(3)
    b = make()
    return a, b


@pytest.mark.parametrize("activation", ["relu", "tanh", "leaky_relu", "sigmoid", "softplus"])
@pytest.mark.parametrize("loss", ["mse", "mae"])
def test_numba_backend_trains_a_plain_mlp_as_torch_does(activation, loss):
    """Same initial weights, data and config (lr schedule, validation split, early stopping): the
    histories and the restored weights agree to float rounding."""
    X, y = _data()
    cfg = TrainConfig(epochs=12, batch_size=32, lr_schedule=((0, 3e-3), (6, 1e-3)), val_fraction=0.2, patience=4,
                      seed=5, progress=False)
    a, b = _twins(lambda: build_mlp(5, (16, 12), 3, activation, negative_slope=0.1))
    fn = None if loss == "mse" else loss_function(loss)
    ha = train(a, X, y, cfg, loss_fn=fn)
    hb = train(b, X, y, TrainConfig(**{**cfg.__dict__, "backend": "numba"}), loss_fn=fn)
    assert (hb.epochs_run, hb.best_epoch, hb.stopped_early, hb.lr) == (ha.epochs_run, ha.best_epoch, ha.stopped_early, ha.lr)
    np.testing.assert_allclose(hb.train_loss, ha.train_loss, rtol=2e-4)
    np.testing.assert_allclose(hb.val_loss, ha.val_loss, rtol=2e-4)
    for p, q in zip(a.parameters(), b.parameters()):
        np.testing.assert_allclose(q.detach().numpy(), p.detach().numpy(), atol=2e-4)


def test_numba_backend_trains_seed_batched_mlps_as_torch_does_seed_by_seed():
    """A SeedBatchedMLP of three seeds on the numba backend: each seed's history equals the torch
    backend's batched run, early stops included (a short patience makes them differ by seed)."""
    X, y = _data(n=400, n_out=2, seed=1)
    cfg = TrainConfig(epochs=40, batch_size=32, lr=1e-2, val_fraction=0.25, patience=3, seed=0, progress=False)
    seeds = (0, 1, 2)
    a, b = (SeedBatchedMLP(5, (8, 8), 2, "tanh", seeds=seeds) for _ in range(2))
    ha = train(a, X, y, cfg, seeds=seeds)
    hb = train(b, X, y, TrainConfig(**{**cfg.__dict__, "backend": "numba"}), seeds=seeds)
    assert any(h.stopped_early for h in ha)
    for h1, h2 in zip(ha, hb):
        assert (h2.epochs_run, h2.best_epoch, h2.stopped_early) == (h1.epochs_run, h1.best_epoch, h1.stopped_early)
        np.testing.assert_allclose(h2.val_loss, h1.val_loss, rtol=2e-4)
    for p, q in zip(a.parameters(), b.parameters()):
        np.testing.assert_allclose(q.detach().numpy(), p.detach().numpy(), atol=2e-4)


def test_numba_backend_refuses_what_it_cannot_train():
    X, y = _data()
    cfg = TrainConfig(epochs=1, progress=False, backend="numba")
    with pytest.raises(ValueError, match="plain MLPs"):
        train(torch.nn.LSTM(5, 3), X, y, cfg)
    with pytest.raises(ValueError, match="one activation"):
        train(torch.nn.Sequential(torch.nn.Linear(5, 4), torch.nn.Softplus(beta=2), torch.nn.Linear(4, 3)), X, y, cfg)
    with pytest.raises(ValueError, match="one activation"):
        train(torch.nn.Sequential(torch.nn.Linear(5, 4), torch.nn.ELU(), torch.nn.Linear(4, 3)), X, y, cfg)
    with pytest.raises(ValueError, match="mean squared or mean absolute"):
        train(build_mlp(5, (4,), 3), X, y, cfg, loss_fn=torch.nn.functional.huber_loss)
    with pytest.raises(ValueError, match="weight decay"):
        train(build_mlp(5, (4,), 3), X, y, TrainConfig(epochs=1, progress=False, backend="numba", weight_decay=1e-3))
    with pytest.raises(ValueError, match="backend must be"):
        TrainConfig(backend="jax")
