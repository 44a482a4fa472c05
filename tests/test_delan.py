"""Tests for studylib.learners.delan: forward-mode physics against autograd, the Coriolis term,
the energy identity, M positive definite, seeds batched = one at a time, and the regressor."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from studylib.learners import DeLaNNet, DeLaNRegressor
from studylib.learners.delan import autograd_terms, lagrangian_terms
from studylib.trainer import TrainConfig, train

D = torch.float64


pytestmark = pytest.mark.usefixtures("one_torch_thread")  # tests/conftest.py


def _states(n_dof, n=40, seed=0, q_amp=0.05):
    g = torch.Generator().manual_seed(seed)
    q = (torch.rand(n, n_dof, generator=g, dtype=D) * 2 - 1) * q_amp
    return q, torch.randn(n, n_dof, generator=g, dtype=D), torch.randn(n, n_dof, generator=g, dtype=D) * 8


def _net(n_dof=2, **kw):
    kw = {"hidden": (16, 16, 16), "seeds": (0, 1), "q_offset": [0.01] * n_dof, "q_scale": [20.0] * n_dof, **kw}
    return DeLaNNet(n_dof, **kw).double()


# ----------------------------------------------------------------------------- forward-mode = autograd


@pytest.mark.parametrize("activation", ["tanh", "softplus", "sigmoid", "relu"])
@pytest.mark.parametrize("outputs", [("softplus", "softplus"), ("relu", "relu")])
def test_forward_mode_equals_autograd_oracle(activation, outputs):
    net = _net(activation=activation, diag_activation=outputs[0], potential_activation=outputs[1],
               mass_scale=0.07, potential_scale=3.0)
    if outputs[1] == "relu":  # this seed's ReLU V is off on every sample; turn it on
        with torch.no_grad():
            net.biases[-1][..., -1] += 1.0
    q, qd, qdd = _states(2)
    fwd = net.terms(q, qd, qdd)
    for s in range(2):
        ref = autograd_terms(net, q, qd, qdd, index=s)
        for key in ("F", "M_qdd", "c", "g", "M", "V"):
            torch.testing.assert_close(fwd[key][s], ref[key], rtol=1e-10, atol=1e-12, msg=key)
        assert ref["c"].abs().max() > 1e-5 and ref["g"].abs().max() > 1e-5  # far above the tolerance


@pytest.mark.parametrize("n_dof", [1, 3])
def test_forward_mode_equals_autograd_for_other_dof(n_dof):
    net = _net(n_dof, q_scale=np.linspace(5.0, 30.0, n_dof), q_offset=np.linspace(-0.02, 0.02, n_dof))
    q, qd, qdd = _states(n_dof, seed=3)
    fwd, ref = net.terms(q, qd, qdd, index=1), autograd_terms(net, q, qd, qdd, index=1)
    for key in ("F", "c", "g", "M"):
        torch.testing.assert_close(fwd[key][0], ref[key], rtol=1e-10, atol=1e-12)


def test_forward_is_the_force_of_terms_and_accepts_shared_or_per_seed_inputs():
    net = _net()
    q, qd, qdd = _states(2)
    X = torch.cat([q, qd, qdd], 1)
    F = net(X)
    assert F.shape == (2, 40, 2)
    torch.testing.assert_close(F, net.terms(q, qd, qdd)["F"], rtol=0, atol=0)
    torch.testing.assert_close(net(X.expand(2, 40, 6)), F, rtol=0, atol=0)
    with pytest.raises(ValueError, match="columns"):
        net(X[:, :5])


# ----------------------------------------------------------------------------- M, c, V


def test_mass_matrix_symmetric_positive_definite_and_potential_non_negative():
    for outputs in [("softplus", "softplus"), ("relu", "relu")]:
        net = _net(diag_activation=outputs[0], potential_activation=outputs[1], hidden=(8,))
        with torch.no_grad():  # push the l_d pre-activations far negative: ReLU off, softplus ~0
            net.biases[-1][..., 1:3] -= 50.0
        q, qd, qdd = _states(2, n=200, q_amp=1.0)
        t = net.terms(q, qd, qdd)
        M = t["M"]
        torch.testing.assert_close(M, M.transpose(-1, -2), rtol=0, atol=0)
        eig = torch.linalg.eigvalsh(M)
        assert eig.min() > 0, outputs
        assert t["V"].min() >= 0


def _arm_mass(q, a=0.08, b=0.01, d=0.03):
    """Mass matrix of a planar 2R arm (N s²/rad)."""
    c2 = torch.cos(q[..., 1])
    m11, m12 = a + 2 * b * c2, d + b * c2
    return torch.stack([torch.stack([m11, m12], -1), torch.stack([m12, torch.full_like(m12, d)], -1)], -2)


def test_coriolis_matches_textbook_2r_arm_and_christoffel_form():
    q, qd, qdd = _states(2, n=30, q_amp=2.0)
    b = 0.01
    L = torch.linalg.cholesky(_arm_mass(q))
    # dL/dq_k by autograd of the Cholesky factor of the hand-made M(q)
    jac = torch.func.vmap(torch.func.jacrev(lambda x: torch.linalg.cholesky(_arm_mass(x))))(q)  # (B, i, j, k)
    dL = jac.permute(0, 3, 1, 2)
    dV = torch.zeros_like(q)
    c = lagrangian_terms(L, dL, dV, qd, qdd)["c"]
    s2 = torch.sin(q[:, 1])
    textbook = torch.stack([-b * s2 * (2 * qd[:, 0] * qd[:, 1] + qd[:, 1] ** 2), b * s2 * qd[:, 0] ** 2], 1)
    torch.testing.assert_close(c, textbook, rtol=1e-10, atol=1e-14)
    dM = torch.func.vmap(torch.func.jacrev(_arm_mass))(q)  # (B, i, j, k) = dM_ij/dq_k
    # Gamma_kij = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k)
    G = 0.5 * (torch.einsum("bkji->bkij", dM) + torch.einsum("bkij->bkij", dM) - torch.einsum("bijk->bkij", dM))
    christoffel = torch.einsum("bkij,bi,bj->bk", G, qd, qd)
    torch.testing.assert_close(c, christoffel, rtol=1e-10, atol=1e-14)
    # the paper's shorthand read literally, c_k = 1/2 q'^T (dM/dq_k) q', is a different vector
    literal = 0.5 * torch.einsum("bi,bijk,bj->bk", qd, dM, qd)
    assert (literal - c).abs().max() > 0.1 * c.abs().max()


def _path(t):
    """A smooth 2-D path q(t) (rad) with its first and second derivatives."""
    w = torch.tensor([1.3, 2.1], dtype=D)
    a = torch.tensor([0.04, 0.03], dtype=D)
    ph = torch.tensor([0.2, 1.0], dtype=D)
    arg = t[:, None] * w + ph
    return a * torch.sin(arg), a * w * torch.cos(arg), -a * w ** 2 * torch.sin(arg)


def test_energy_identity_along_a_path():
    net = _net()
    dt = 1e-4
    t = torch.linspace(0, 3, 301, dtype=D)
    q, qd, qdd = _path(t)
    terms = net.terms(q, qd, qdd)
    power = torch.einsum("sbi,bi->sb", terms["F"] - terms["g"], qd)  # q'^T (F - dV/dq), W
    kinetic = lambda tt: 0.5 * torch.einsum("bi,sbij,bj->sb", _path(tt)[1], net.terms(*_path(tt))["M"], _path(tt)[1])
    dT = (kinetic(t + dt) - kinetic(t - dt)) / (2 * dt)  # central difference, error ~ dt^2
    torch.testing.assert_close(power, dT, rtol=1e-6, atol=1e-7 * power.abs().max().item())
    assert power.abs().max() > 1e-3
    # without c the balance is off by 1/2 q'^T M' q' (so the check above can fail).  (The paper's
    # literal shorthand would pass it: it differs from c by a vector orthogonal to q'; the 2R-arm
    # test above is what tells them apart.)
    power_no_c = torch.einsum("sbi,bi->sb", terms["M_qdd"], qd)
    assert (power_no_c - dT).abs().max() > 1e4 * (power - dT).abs().max()


# ----------------------------------------------------------------------------- seeds together


def test_seed_slices_equal_one_seed_modules():
    many, one = DeLaNNet(2, (8, 8), seeds=(3, 7, 11)), DeLaNNet(2, (8, 8), seeds=(7,))
    for wm, wo in zip(list(many.parameters()), list(one.parameters())):
        assert torch.equal(wm[1], wo[0])
    assert not torch.equal(many.weights[0][0], many.weights[0][1])


def _synthetic(n, seed=0, b=0.01):
    """A 2-DOF plant: the 2R arm's M(q) with its textbook Coriolis vector, springs with a cubic
    term.  X = [q, q', q''] (rad, rad/s, rad/s²), F (N)."""
    rng = np.random.default_rng(seed)
    X = np.concatenate([rng.uniform(-0.05, 0.05, (n, 2)), rng.normal(0, 0.5, (n, 2)), rng.normal(0, 8, (n, 2))], 1)
    q, qd, qdd = X[:, :2], X[:, 2:4], X[:, 4:]
    M = _arm_mass(torch.as_tensor(q), b=b).numpy()
    s2 = np.sin(q[:, 1])
    c = np.stack([-b * s2 * (2 * qd[:, 0] * qd[:, 1] + qd[:, 1] ** 2), b * s2 * qd[:, 0] ** 2], 1)
    g = np.array([40.0, 25.0]) * q + np.stack([8 * (q[:, 0] - q[:, 1]) + 300 * q[:, 0] ** 3, -8 * (q[:, 0] - q[:, 1])], 1)
    return X, np.einsum("bij,bj->bi", M, qdd) + c + g


def test_batched_training_equals_one_seed_at_a_time():
    X, y = _synthetic(300)
    cfg = TrainConfig(epochs=3, batch_size=32, lr_schedule=((0, 1e-3), (2, 1e-4)), val_fraction=0.3, progress=False)
    kw = dict(hidden=(16, 16), q_offset=[0, 0], q_scale=[20, 20])
    seeds = (0, 4)
    many = DeLaNNet(2, seeds=seeds, **kw)
    hists = train(many, X, y, cfg, seeds=seeds)
    for s, seed in enumerate(seeds):
        one = DeLaNNet(2, seeds=(seed,), **kw)
        hist = train(one, X, y, replace(cfg, seed=seed), seeds=(seed,))[0]
        for wm, wo in zip(many.parameters(), one.parameters()):
            torch.testing.assert_close(wm[s], wo[0], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(hists[s].val_loss, hist.val_loss, rtol=1e-5)
        assert hists[s].best_epoch == hist.best_epoch


# ----------------------------------------------------------------------------- the regressor


@pytest.fixture(scope="module")
def fitted():
    X, y = _synthetic(3000)
    cfg = TrainConfig(epochs=8, batch_size=32, lr=3e-3, val_fraction=0.3, progress=False)
    return DeLaNRegressor(hidden=(32, 32), seeds=(0, 1, 2), config=cfg).fit(X, y), X, y


def test_regressor_learns_the_plant_and_its_mass_matrix(fitted):
    model, X, y = fitted
    Xt, yt = _synthetic(500, seed=1)
    rms = np.sqrt(np.mean(yt ** 2))
    mae = np.abs(model.predict(Xt) - yt).mean()
    assert mae < 0.05 * rms, (mae, rms)
    M = model.mass_matrix(np.zeros((1, 2)))[0]
    true = _arm_mass(torch.zeros(1, 2, dtype=D))[0].numpy()
    np.testing.assert_allclose(M, true, rtol=0.25, atol=0.01)


def test_regressor_seed_bookkeeping(fitted):
    model, X, y = fitted
    assert model.val_mae_.shape == (3,) and model.val_mae_dof_.shape == (3, 2)
    assert model.best_seed_ == model.seeds_[int(np.argmin(model.val_mae_))]
    assert len(model.histories_) == 3 and all(h.epochs_run == 8 for h in model.histories_)
    every = model.predict_all(X[:50])
    np.testing.assert_allclose(model.predict(X[:50], seed=2), every[2], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(model.predict(X[:50]), every[model.best_index_], rtol=1e-6, atol=1e-7)
    assert not np.allclose(every[0], every[1])
    with pytest.raises(ValueError, match="not trained"):
        model.predict(X[:5], seed=9)


def test_regressor_parts_add_up_and_potential_is_the_force_potential(fitted):
    model, X, y = fitted
    p = model.parts(X[:100])
    np.testing.assert_allclose(p["M_qdd"] + p["c"] + p["g"], p["F"], rtol=1e-5, atol=1e-6)
    # M q'' from parts equals mass_matrix(q) @ q''
    M = model.mass_matrix(X[:100, :2])
    np.testing.assert_allclose(np.einsum("bij,bj->bi", M, X[:100, 4:]), p["M_qdd"], rtol=1e-4, atol=1e-5)
    # g = dV/dq: central differences of potential(q) (float32 network, so a loose tolerance)
    h = 1e-3
    q = X[:20, :2]
    fd = np.stack([(model.potential(q + h * e) - model.potential(q - h * e)) / (2 * h) for e in np.eye(2)], 1)
    g = model.parts(np.concatenate([q, 0 * q, 0 * q], 1))["g"]
    np.testing.assert_allclose(fd, g, rtol=2e-2, atol=2e-2 * np.abs(g).max())


@pytest.mark.parametrize("kw", [{"activation": "gelu"}, {"hidden": (0,)}, {"hidden": ()}, {"seeds": ()},
                                {"diag_activation": "tanh"}, {"q_scaling": "robust"}, {"loss": "huber"},
                                {"mass_scale": -1.0}])
def test_regressor_rejects_bad_hyperparameters(kw):
    X, y = _synthetic(40)
    with pytest.raises(ValueError):
        DeLaNRegressor(**{"hidden": (4,), "seeds": (0,), "config": TrainConfig(epochs=1, progress=False), **kw}).fit(X, y)


def test_regressor_rejects_wrong_columns():
    X, y = _synthetic(40)
    reg = DeLaNRegressor(hidden=(4,), seeds=(0,), config=TrainConfig(epochs=1, progress=False))
    with pytest.raises(ValueError, match="qdd"):
        reg.fit(X[:, :5], y)
    with pytest.raises(ValueError, match="qdd"):
        reg.fit(X, y[:, :1])


def test_regressor_shares_one_validation_split_and_trains_on_mae():
    """Without X_val the split is drawn once (config.seed) for all seeds: each seed's validation
    MAE is then its error on the same held-out rows, which we recompute here."""
    from studylib.trainer import split_indices

    X, y = _synthetic(400)
    cfg = TrainConfig(epochs=2, batch_size=32, val_fraction=0.25, seed=3, progress=False)
    model = DeLaNRegressor(hidden=(8,), seeds=(0, 1), config=cfg, loss="mae").fit(X, y)
    fit_idx, val_idx = split_indices(400, (0.75, 0.25), 3)
    every = model.predict_all(X[val_idx])
    np.testing.assert_allclose(model.val_mae_, np.abs(every - y[val_idx]).mean((1, 2)), rtol=1e-6)
    np.testing.assert_allclose(model.train_mae_, np.abs(model.predict_all(X[fit_idx]) - y[fit_idx]).mean((1, 2)),
                               rtol=1e-6)
    # the MAE loss reached the trainer: its validation loss is that MAE (float32 network)
    for s, h in enumerate(model.histories_):
        np.testing.assert_allclose(h.best_val_loss, model.val_mae_[s], rtol=1e-4)
