"""DeLaN with a non-conservative term: the friction law recovers a plant's friction, takes power,
and seeds trained together equal seeds trained alone; DeLaN ∥ FNN is the sum of its parts."""

import numpy as np
import pytest
import torch

from studylib.learners import DeLaNNet, DeLaNRegressor
from studylib.learners.delan_variants import DeLaNFNNNet, DeLaNFNNRegressor, FrictionDeLaNNet, FrictionDeLaNRegressor
from studylib.learners.mlp import SeedBatchedMLP
from studylib.trainer import TrainConfig

M, K, B, C = 0.5, 2.0, 0.3, 0.2  # a 1-DOF plant: F = M q'' + K q + B q' + C sign(q')


pytestmark = pytest.mark.usefixtures("one_torch_thread")  # tests/conftest.py


def _plant_data(n=1000, seed=0):
    rng = np.random.default_rng(seed)
    q, qd, qdd = rng.uniform(-1, 1, (n, 1)), rng.uniform(-2, 2, (n, 1)), rng.uniform(-5, 5, (n, 1))
    return np.hstack([q, qd, qdd]), M * qdd + K * q + B * qd + C * np.sign(qd)


def test_friction_law_recovers_the_plants_viscous_and_coulomb_coefficients():
    X, y = _plant_data(2000)
    cfg = TrainConfig(epochs=100, batch_size=64, lr=3e-3, val_fraction=0.2, progress=False)
    fr = FrictionDeLaNRegressor(n_dof=1, hidden=(16, 16), seeds=(0,), config=cfg).fit(X, y)
    plain = DeLaNRegressor(n_dof=1, hidden=(16, 16), seeds=(0,), config=cfg).fit(X, y)
    f_v, f_c = (c[0, 0] for c in fr.friction_)
    assert f_v == pytest.approx(B, rel=0.05) and f_c == pytest.approx(C, rel=0.05)
    # a conservative DeLaN cannot represent friction: its error stays near the friction's size
    assert fr.val_mae_[0] < 0.02 < 0.2 < plain.val_mae_[0]


def test_friction_force_takes_power_and_is_odd_in_velocity():
    net = FrictionDeLaNNet(DeLaNNet(2, (8,), seeds=(0, 1)), v_c=0.05)
    with torch.no_grad():
        net.raw_viscous.normal_()
        net.raw_coulomb.normal_()
        qd = torch.randn(2, 50, 2)
        f = net.friction(qd)
        assert torch.all((qd * f).sum(-1) >= 0)
        torch.testing.assert_close(net.friction(-qd), -f)


def test_seeds_trained_together_equal_each_seed_trained_alone():
    X, y = _plant_data(300)
    cfg = TrainConfig(epochs=3, batch_size=32, val_fraction=0.2, progress=False)
    both = FrictionDeLaNRegressor(n_dof=1, hidden=(8, 8), seeds=(3, 7), config=cfg).fit(X, y)
    alone = FrictionDeLaNRegressor(n_dof=1, hidden=(8, 8), seeds=(7,), config=cfg).fit(X, y)
    np.testing.assert_allclose(both.predict_all(X)[1], alone.predict_all(X)[0], rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(both.friction_[0][1], alone.friction_[0][0], rtol=1e-4)


def test_delan_fnn_is_delan_plus_the_fnn_and_its_loss_penalises_the_fnn():
    delan = DeLaNNet(2, (8,), seeds=(0, 1))
    fnn = SeedBatchedMLP(6, (8,), 2, "tanh", seeds=(0, 1))
    off, scale = np.arange(6.0), np.full(6, 0.5)
    net = DeLaNFNNNet(delan, fnn, off, scale)
    X = torch.randn(2, 20, 6)
    out = net(X)
    with torch.no_grad():
        torch.testing.assert_close(out[..., :2], delan(X) + fnn((X - torch.arange(6.0)) * 0.5))
        torch.testing.assert_close(out[..., 2:], fnn((X - torch.arange(6.0)) * 0.5))
    reg = DeLaNFNNRegressor(n_dof=2, penalty=2.0)
    loss = reg._loss()
    pred, target = out[0].detach(), torch.zeros(20, 2)
    expected = torch.mean(pred[:, :2] ** 2) + 2.0 * torch.mean(pred[:, 2:] ** 2)
    torch.testing.assert_close(loss(pred, target), expected)


def test_delan_fnn_fits_what_delan_alone_cannot():
    X, y = _plant_data(600)
    cfg = TrainConfig(epochs=30, batch_size=32, lr=3e-3, val_fraction=0.2, progress=False)
    both = DeLaNFNNRegressor(n_dof=1, hidden=(16, 16), fnn_hidden=(16,), seeds=(0,), penalty=0.01, config=cfg).fit(X, y)
    plain = DeLaNRegressor(n_dof=1, hidden=(16, 16), seeds=(0,), config=cfg).fit(X, y)
    assert both.val_mae_[0] < 0.5 * plain.val_mae_[0]
    assert both.predict(X).shape == (600, 1)
    with pytest.raises(NotImplementedError):
        both.parts(X)
