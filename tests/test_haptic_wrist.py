"""Study 04's own logic: targets, normalisation, split, data set and the scorecard's decisions."""

import numpy as np
import pytest

from studylib import studies
from studylib.plants import Dataset
from studylib.studies import haptic_wrist as hw


@pytest.fixture(scope="module")
def P():
    return studies.resolve(hw.STUDY, "ci")


class _Plant:
    class params:
        limits = (1.0, 0.5, 0.25)

    @staticmethod
    def gravity(q):
        return 0.3 * np.sin(q)


def test_targets_follow_joint_limits(P):
    T = hw.make_targets(P.replace(n_targets=4000), _Plant)
    assert T.shape == (4000, 3)
    assert np.all(np.abs(T) <= np.array(_Plant.params.limits))
    # std = sigma_fraction · half range = limit / 3 (clipping at 3 sigma trims < 1 %)
    np.testing.assert_allclose(T.std(axis=0), np.array(_Plant.params.limits) / 3, rtol=0.05)
    np.testing.assert_allclose(T.mean(axis=0), 0, atol=0.03)


def test_zscore_whole_data():
    X = np.random.default_rng(1).normal(3.0, 2.0, size=(500, 4))
    Z = hw.zscore(X)
    np.testing.assert_allclose(Z.mean(axis=0), 0, atol=1e-12)
    np.testing.assert_allclose(Z.std(axis=0), 1, atol=1e-12)
    assert np.all(hw.zscore(np.ones((5, 2))) == 0), "a constant column must not divide by zero"


def test_split_partitions(P):
    s = hw.split(1000, P)
    allidx = np.concatenate([s.train, s.val, s.test])
    assert sorted(allidx.tolist()) == list(range(1000))
    assert (len(s.train), len(s.val), len(s.test)) == (700, 150, 150)


def _ds(n=40):
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, size=(2 * n, 3))
    qd = np.where(np.arange(2 * n)[:, None] % 2 == 0, 1e-4, 1.0) * rng.normal(size=(2 * n, 3))
    phase = (np.arange(2 * n) % 2 == 1).astype(int)
    tau = _Plant.gravity(q) + 0.1 * qd
    return Dataset(t=np.arange(2 * n) * 0.1, q=q, qd=qd, tau=tau, extras={"phase": phase})


def test_arrival_and_motion_split_by_phase():
    ds = _ds()
    assert np.all(hw.arrival(ds).extras["phase"] == 0) and len(hw.arrival(ds)) == 40
    assert np.all(hw.motion(ds).extras["phase"] == 1) and len(hw.motion(ds)) == 40


def test_effort_decomposition_hand_case():
    ds = _ds()
    arr = hw.effort_decomposition(hw.arrival(ds), _Plant)
    mot = hw.effort_decomposition(hw.motion(ds), _Plant)
    assert arr["gravity_r2"] > 0.9999 and arr["rms_effort_minus_gravity"] < 1e-4
    assert mot["gravity_r2"] < arr["gravity_r2"]
    assert np.isclose(mot["rms_effort_minus_gravity"], np.sqrt(((0.1 * hw.motion(ds).qd) ** 2).mean()))


def _row(train, test):
    return {"train_rmse": train, "test_rmse": test, "train_nrmse": train / 2, "test_nrmse": test / 2}


def _decomp():
    d = {"gravity_r2": 0.99, "rms_effort": 0.2, "rms_effort_minus_gravity": 0.01, "median_abs_qd": 0.001}
    return {"arrival": d, "motion": d}


def test_claims_decided_by_numbers():
    t1 = {"q,dq": _row(0.10, 0.11), "q": _row(0.10, 0.112), "dq": _row(0.20, 0.21)}
    t2 = {"MLP (ours)": _row(0.10, 0.11), "LM-MLP (fitnet stand-in)": _row(0.12, 0.13),
          "RBF network": _row(0.09, 0.14)}
    motion = {"motion": {"q": _row(0.3, 0.3), "q,dq": _row(0.2, 0.2), "q,dq,ddq": _row(0.1, 0.1)}}
    got = {c["id"]: c for c in hw.claims(t1, t2, _decomp(), motion)}
    assert all(got[k]["holds"] for k in ("q_alone_suffices", "dq_alone_worse", "no_overfitting",
                                         "mlp_beats_lm_mlp", "mlp_beats_rbf", "rbf_fits_train_best"))
    assert got["q_alone_suffices"]["ours"] == pytest.approx(0.112 / 0.11, abs=1e-4)
    assert got["q_alone_suffices"]["paper_value"] == pytest.approx(0.1293 / 0.1292, abs=1e-4)
    assert not got["error_level"]["holds"], "test NRMSE 0.055 is not within 2x of 0.1466"
    # flip each comparison and the verdicts must flip
    t1b = {"q,dq": _row(0.10, 0.11), "q": _row(0.12, 0.13), "dq": _row(0.10, 0.115)}
    t2b = {"MLP (ours)": _row(0.10, 0.11), "LM-MLP (fitnet stand-in)": _row(0.08, 0.09),
           "RBF network": _row(0.12, 0.10)}
    bad = {c["id"]: c for c in hw.claims(t1b, t2b, _decomp(), motion)}
    assert not any(bad[k]["holds"] for k in ("q_alone_suffices", "dq_alone_worse", "mlp_beats_lm_mlp",
                                             "mlp_beats_rbf", "rbf_fits_train_best"))
    t1c = {k: _row(0.10, 0.13) for k in hw.FEATURES}
    assert not {c["id"]: c for c in hw.claims(t1c, t2, _decomp(), motion)}["no_overfitting"]["holds"]
    for c in got.values():
        assert set(c) == {"id", "claim", "paper_value", "ours", "holds", "note"}


def test_bad_parameters_rejected(P):
    from studylib.params import ParameterError

    for bad in ({"n_targets": 10}, {"sigma_fraction": 0.0}, {"split": (0.5, 0.6, -0.1)}, {"patience": -1}):
        with pytest.raises(ParameterError):
            P.replace(**bad)
