"""Tests for studylib.trainer: determinism, early stopping, lr schedule, splits, seeds."""

import numpy as np
import pytest
import torch
from torch import nn

from studylib.trainer import History, TrainConfig, set_seed, split_indices, train, train_seeds


def _data(n=64, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, (n, 3))
    y = np.stack([np.sin(X[:, 0]) + X[:, 1] * X[:, 2], np.cos(X[:, 1])], axis=1)
    return X, y


def _net(seed=0, n_in=3, n_out=2, width=16):
    set_seed(seed)
    return nn.Sequential(nn.Linear(n_in, width), nn.Tanh(), nn.Linear(width, n_out))


def _cfg(**kw):
    return TrainConfig(**{"epochs": 5, "batch_size": 8, "lr": 1e-2, "progress": False, **kw})


def _same_weights(a: nn.Module, b: nn.Module) -> bool:
    sa, sb = a.state_dict(), b.state_dict()
    return sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)


# ----------------------------------------------------------------------------- determinism


def test_same_init_and_config_give_identical_weights_and_losses():
    X, y = _data()
    m1, m2 = _net(), _net()
    h1, h2 = train(m1, X, y, _cfg()), train(m2, X, y, _cfg())
    assert _same_weights(m1, m2)
    assert h1.train_loss == h2.train_loss and h1.val_loss == h2.val_loss


def test_different_seed_shuffles_differently():
    X, y = _data()
    m1, m2 = _net(), _net()
    h1, h2 = train(m1, X, y, _cfg(seed=0)), train(m2, X, y, _cfg(seed=1))
    assert not _same_weights(m1, m2)
    assert h1.train_loss != h2.train_loss


def test_train_does_not_disturb_callers_global_rng():
    X, y = _data()
    model = _net()  # (seeds the global RNG itself, so build it first)
    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    train(model, X, y, _cfg(epochs=2))
    assert torch.equal(torch.rand(3), expected)


def test_dropout_model_is_deterministic():
    X, y = _data()

    def make():
        set_seed(0)
        return nn.Sequential(nn.Linear(3, 16), nn.ReLU(), nn.Dropout(0.3), nn.Linear(16, 2))

    m1, m2 = make(), make()
    torch.manual_seed(1)  # different global state before each call must not matter
    train(m1, X, y, _cfg())
    torch.manual_seed(2)
    train(m2, X, y, _cfg())
    assert _same_weights(m1, m2)


# ----------------------------------------------------------------------------- best weights / early stopping


def _overfit_problem():
    """Few noisy training points, a big net and a clean validation set: validation loss turns up."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (12, 1))
    y = X + rng.normal(0, 0.5, X.shape)
    Xv = np.linspace(-1, 1, 100)[:, None]
    set_seed(0)
    model = nn.Sequential(nn.Linear(1, 128), nn.Tanh(), nn.Linear(128, 128), nn.Tanh(), nn.Linear(128, 1))
    return model, X, y, Xv, Xv.copy()


def _val_loss(model, Xv, yv) -> float:
    with torch.no_grad():
        pred = model(torch.as_tensor(Xv, dtype=torch.float32))
        return nn.functional.mse_loss(pred, torch.as_tensor(yv, dtype=torch.float32)).item()


def test_early_stopping_stops_and_restores_best_weights():
    model, X, y, Xv, yv = _overfit_problem()
    patience = 5
    hist = train(model, X, y, _cfg(epochs=400, batch_size=12, lr=1e-2, patience=patience), Xv, yv)
    assert hist.stopped_early and hist.epochs_run < 400
    assert hist.best_epoch == hist.epochs_run - 1 - patience
    assert hist.best_val_loss == min(hist.val_loss) == hist.val_loss[hist.best_epoch]
    assert hist.val_loss[-1] > hist.best_val_loss  # the last weights are worse ...
    assert _val_loss(model, Xv, yv) == hist.best_val_loss  # ... and were replaced by the best


def test_without_patience_all_epochs_run_and_best_is_restored():
    model, X, y, Xv, yv = _overfit_problem()
    hist = train(model, X, y, _cfg(epochs=60, batch_size=12, lr=1e-2), Xv, yv)
    assert hist.epochs_run == len(hist.val_loss) == len(hist.train_loss) == 60
    assert not hist.stopped_early
    assert hist.best_epoch < 59 and hist.val_loss[-1] > hist.best_val_loss
    assert _val_loss(model, Xv, yv) == hist.best_val_loss


def test_val_fraction_zero_validates_on_training_data():
    X, y = _data(n=40)
    model = _net()
    hist = train(model, X, y, _cfg(epochs=3, val_fraction=0.0))
    assert _val_loss(model, X, y) == pytest.approx(hist.best_val_loss, rel=1e-6)


# ----------------------------------------------------------------------------- lr schedule


def test_lr_schedule_is_recorded_per_epoch():
    X, y = _data()
    cfg = _cfg(epochs=7, lr=5e-2, lr_schedule=((2, 1e-2), (5, 1e-3)))
    hist = train(_net(), X, y, cfg)
    assert hist.lr == [5e-2, 5e-2, 1e-2, 1e-2, 1e-2, 1e-3, 1e-3]


def test_lr_schedule_reaches_the_optimizer():
    # w*x with x=1 and a far-away target: Adam's steps have size ~lr, so w ends near sum(lr per epoch)
    X, y = np.ones((4, 1)), np.full((4, 1), 100.0)
    model = nn.Linear(1, 1, bias=False)
    with torch.no_grad():
        model.weight.zero_()
    cfg = _cfg(epochs=4, batch_size=4, val_fraction=0.0, lr_schedule=((0, 1e-2), (2, 1e-3)))
    train(model, X, y, cfg)
    assert model.weight.item() == pytest.approx(2 * 1e-2 + 2 * 1e-3, rel=1e-3)


# ----------------------------------------------------------------------------- config and inputs


@pytest.mark.parametrize("kw", [
    {"epochs": 0}, {"batch_size": 0}, {"lr": 0.0}, {"val_fraction": 1.0}, {"val_fraction": -0.1},
    {"patience": 0}, {"weight_decay": -1.0}, {"lr_schedule": ((5, 1e-3), (2, 1e-4))},
    {"lr_schedule": ((0, -1e-3),)}, {"lr_schedule": ((0,),)},
])
def test_config_rejects_bad_values(kw):
    with pytest.raises(ValueError):
        TrainConfig(**kw)


def test_output_target_shape_mismatch_is_an_error():
    X, y = _data()
    with pytest.raises(ValueError, match="shape"):
        train(_net(n_out=1), X, y[:, 0], _cfg())  # model gives (N, 1), y is (N,)


def test_mismatched_sample_counts_and_half_validation_set_are_errors():
    X, y = _data()
    with pytest.raises(ValueError, match="samples"):
        train(_net(), X, y[:-1], _cfg())
    with pytest.raises(ValueError, match="both"):
        train(_net(), X, y, _cfg(), X_val=X)


def test_accepts_tensors_and_returns_history():
    X, y = _data()
    hist = train(_net(), torch.as_tensor(X), torch.as_tensor(y), _cfg(epochs=2))
    assert isinstance(hist, History) and hist.epochs_run == 2 and 0 <= hist.best_epoch < 2


# ----------------------------------------------------------------------------- splits and seeds


def test_split_indices_partitions_exactly():
    parts = split_indices(101, (0.7, 0.15, 0.15), seed=3)
    joined = np.concatenate(parts)
    assert len(joined) == 101 and np.array_equal(np.sort(joined), np.arange(101))  # no overlap, no gap
    assert [len(p) for p in parts] == [71, 15, 15]
    again = split_indices(101, (0.7, 0.15, 0.15), seed=3)
    other = split_indices(101, (0.7, 0.15, 0.15), seed=4)
    assert all(np.array_equal(a, b) for a, b in zip(parts, again))
    assert not np.array_equal(parts[0], other[0])


@pytest.mark.parametrize("fractions", [(0.5, 0.4), (0.7, -0.1, 0.4), ()])
def test_split_indices_rejects_bad_fractions(fractions):
    with pytest.raises(ValueError):
        split_indices(10, fractions)


def test_train_seeds_reproduces_per_seed():
    X, y = _data(n=32)
    out = train_seeds(lambda s: nn.Sequential(nn.Linear(3, 8), nn.Tanh(), nn.Linear(8, 2)),
                      X, y, _cfg(epochs=2), seeds=[0, 0, 1])
    (m0, h0), (m0b, h0b), (m1, _) = out
    assert _same_weights(m0, m0b) and h0.val_loss == h0b.val_loss
    assert not _same_weights(m0, m1)


# ----------------------------------------------------------------------------- seeds trained together


class _SeedBatchedNet(nn.Module):
    """The one-hidden-layer tanh net of :func:`_net` for S seeds at once: weights (S, out, in),
    slice s copied from ``_net(seeds[s])``, so it starts where the one-seed nets start."""

    def __init__(self, seeds, width=16):
        super().__init__()
        nets = [_net(s, width=width) for s in seeds]
        self.w1 = nn.Parameter(torch.stack([n[0].weight.detach().T for n in nets]))  # (S, in, h)
        self.b1 = nn.Parameter(torch.stack([n[0].bias.detach()[None] for n in nets]))  # (S, 1, h)
        self.w2 = nn.Parameter(torch.stack([n[2].weight.detach().T for n in nets]))
        self.b2 = nn.Parameter(torch.stack([n[2].bias.detach()[None] for n in nets]))

    def forward(self, x):  # (S, B, in) -> (S, B, out)
        return torch.baddbmm(self.b2, torch.tanh(torch.baddbmm(self.b1, x, self.w1)), self.w2)

    def seed_weights(self, s):
        return [self.w1[s].T, self.b1[s, 0], self.w2[s].T, self.b2[s, 0]]


def _one_seed_weights(net):
    return [net[0].weight, net[0].bias, net[2].weight, net[2].bias]


def _assert_seed_runs_match(batched, hists, seeds, singles):
    for s, (seed, (net, hist)) in enumerate(zip(seeds, singles)):
        for a, b in zip(batched.seed_weights(s), _one_seed_weights(net)):
            torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)
        assert hists[s].best_epoch == hist.best_epoch and hists[s].epochs_run == hist.epochs_run
        assert hists[s].stopped_early == hist.stopped_early and hists[s].lr == hist.lr
        np.testing.assert_allclose(hists[s].train_loss, hist.train_loss, rtol=1e-5)
        np.testing.assert_allclose(hists[s].val_loss, hist.val_loss, rtol=1e-5)


@pytest.mark.parametrize("split", ["own", "explicit"])
def test_seeds_batched_equal_one_seed_at_a_time(split):
    X, y = _data(n=80)
    Xv, yv = _data(n=30, seed=5) if split == "explicit" else (None, None)
    seeds = (0, 3, 7)
    cfg = _cfg(epochs=6, lr_schedule=((0, 1e-2), (4, 1e-3)), val_fraction=0.25)
    batched = _SeedBatchedNet(seeds)
    hists = train(batched, X, y, cfg, Xv, yv, seeds=seeds)
    assert isinstance(hists, list) and len(hists) == 3
    singles = []
    for seed in seeds:
        net = _net(seed)
        singles.append((net, train(net, X, y, _cfg(epochs=6, lr_schedule=((0, 1e-2), (4, 1e-3)),
                                                   val_fraction=0.25, seed=seed), Xv, yv)))
    _assert_seed_runs_match(batched, hists, seeds, singles)
    # the seeds really differ (own shuffles and starts), so the test above compares something
    assert hists[0].train_loss != hists[1].train_loss


def test_seeds_batched_early_stopping_and_best_weights_per_seed():
    model, X, y, Xv, yv = _overfit_problem()  # (model unused: one per seed below)
    seeds = (0, 1)

    def one(seed):
        set_seed(seed)
        return nn.Sequential(nn.Linear(1, 16), nn.Tanh(), nn.Linear(16, 1))

    class Batched(_SeedBatchedNet):
        def __init__(self):
            nn.Module.__init__(self)
            nets = [one(s) for s in seeds]
            self.w1 = nn.Parameter(torch.stack([n[0].weight.detach().T for n in nets]))
            self.b1 = nn.Parameter(torch.stack([n[0].bias.detach()[None] for n in nets]))
            self.w2 = nn.Parameter(torch.stack([n[2].weight.detach().T for n in nets]))
            self.b2 = nn.Parameter(torch.stack([n[2].bias.detach()[None] for n in nets]))

    cfg = dict(epochs=300, batch_size=4, lr=3e-2, patience=4)
    batched = Batched()
    hists = train(batched, X, y, _cfg(**cfg), Xv, yv, seeds=seeds)
    singles = [(net, train(net, X, y, _cfg(**cfg, seed=s), Xv, yv)) for s, net in zip(seeds, map(one, seeds))]
    assert all(h.stopped_early for h in hists)
    assert hists[0].epochs_run != hists[1].epochs_run  # they stop at different epochs ...
    _assert_seed_runs_match(batched, hists, seeds, singles)  # ... and each ends as its own run


def test_seeds_batched_custom_loss_is_applied_per_seed():
    X, y = _data(n=48)
    seeds = (2, 4)
    l1 = torch.nn.functional.l1_loss
    batched = _SeedBatchedNet(seeds)
    hists = train(batched, X, y, _cfg(epochs=3), loss_fn=l1, seeds=seeds)
    singles = [(net, train(net, X, y, _cfg(epochs=3, seed=s), loss_fn=l1)) for s, net in zip(seeds, map(_net, seeds))]
    _assert_seed_runs_match(batched, hists, seeds, singles)


def test_seeds_need_the_seed_axis_on_every_parameter():
    X, y = _data()
    with pytest.raises(ValueError, match="seed axis"):
        train(_net(), X, y, _cfg(), seeds=(0, 1, 2))
    with pytest.raises(ValueError, match="at least one"):
        train(_SeedBatchedNet((0,)), X, y, _cfg(), seeds=())
    with pytest.raises(ValueError, match="shape"):
        train(_SeedBatchedNet((0, 1)), X, y[:, :1], _cfg(), seeds=(0, 1))


def test_train_equals_a_plain_adam_loop_bit_for_bit():
    """train's Adam (multi-tensor) gives exactly the weights of a hand-written loop with torch's
    per-parameter Adam, the same shuffles and the best-epoch restore (weight decay on)."""
    X, y = _data(n=50)
    cfg = _cfg(epochs=4, batch_size=8, lr=1e-2, weight_decay=1e-3, val_fraction=0.0, seed=5)
    model = _net(1)
    hist = train(model, X, y, cfg)
    ref = _net(1)
    Xt, yt = torch.as_tensor(X, dtype=torch.float32), torch.as_tensor(y, dtype=torch.float32)
    opt = torch.optim.Adam(ref.parameters(), lr=1e-2, weight_decay=1e-3, foreach=False)
    gen = torch.Generator().manual_seed(5)
    best, best_state = float("inf"), None
    for _ in range(4):
        perm = torch.randperm(50, generator=gen)
        for start in range(0, 50, 8):
            idx = perm[start:start + 8]
            opt.zero_grad()
            nn.functional.mse_loss(ref(Xt[idx]), yt[idx]).backward()
            opt.step()
        with torch.no_grad():
            val = nn.functional.mse_loss(ref(Xt), yt).item()
        if val < best:
            best, best_state = val, {k: v.clone() for k, v in ref.state_dict().items()}
    ref.load_state_dict(best_state)
    assert _same_weights(model, ref) and hist.best_val_loss == best


def test_fused_adam_is_the_same_update_to_rounding():
    X, y = _data(n=80)
    runs = {}
    for fused in (False, True):
        net = _net(1)
        hist = train(net, X, y, _cfg(epochs=5, lr=1e-2, fused_adam=fused))
        runs[fused] = (torch.cat([p.detach().flatten() for p in net.parameters()]), hist)
    (w0, h0), (w1, h1) = runs[False], runs[True]
    assert torch.allclose(w0, w1, atol=1e-5) and h0.best_epoch == h1.best_epoch
    np.testing.assert_allclose(h0.val_loss, h1.val_loss, rtol=1e-4)
    w_init = torch.cat([p.detach().flatten() for p in _net(1).parameters()])
    assert (w0 - w_init).abs().max() > 1e-3  # the weights moved, so the comparison above compares something
    with pytest.raises(ValueError, match="fused_adam"):
        TrainConfig(fused_adam="yes")
