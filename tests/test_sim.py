"""Physics checks of the PyBullet session and the URDF builder, on small generated chains."""

import numpy as np
import pytest

from studylib import urdf as U
from studylib.sim import Recorder, Session

# A full (non-diagonal) inertia tensor: checks PyBullet keeps the products of inertia.
FULL_INERTIA = (2e-3, 2.5e-3, 3e-3, 2e-4, -1e-4, 3e-4)


def chain_text(limits=True):
    """A 3-joint chain with rotated joint origins and a full inertia tensor on the middle link."""
    base = U.Link("base", 1.0, shapes=[U.Shape("box", (0.1, 0.1, 0.05), colour="dark")])
    l1 = U.Link("l1", 0.8, (0.1, 0.0, 0.02), U.box_inertia(0.8, (0.2, 0.04, 0.04)),
                [U.Shape("box", (0.2, 0.04, 0.04), (0.1, 0, 0))])
    l2 = U.Link("l2", 0.5, (0.08, 0.01, 0.0), FULL_INERTIA,
                [U.Shape("cylinder", (0.02, 0.16), (0.08, 0, 0), axis="x", colour="orange")])
    l3 = U.Link("l3", 0.3, (0.05, 0.0, -0.01), U.cylinder_inertia(0.3, 0.02, 0.1, "x"),
                [U.Shape("cylinder", (0.02, 0.1), (0.05, 0, 0), axis="x", colour="blue")])
    lim = (-2.0, 2.0) if limits else (None, None)
    joints = [U.Joint("j1", "base", "l1", (0, 0, 0.05), (0.3, 0.0, 0.0), (0, 0, 1), *lim),
              U.Joint("j2", "l1", "l2", (0.2, 0, 0), (0.0, 0.4, 0.2), (0, 1, 0), *lim),
              U.Joint("j3", "l2", "l3", (0.16, 0, 0), (-0.5, 0.0, 0.3), (0.6, 0.0, 0.8), *lim)]
    return U.chain_urdf("chain", [base, l1, l2, l3], joints)



def _worst_inverse_dynamics_residual(actuate, seed: int, steps: int, tau_max: float) -> float:
    """Apply random torques with ``actuate(body, tau)`` from a random state; return the largest
    |ID(q, qd, (qd_next - qd)/dt) - tau| over the run (PyBullet integrates its own ID exactly)."""
    rng = np.random.default_rng(seed)
    with Session(dt=1e-3) as s:
        body = s.load(chain_text(limits=False))
        q, qd = rng.uniform(-1, 1, 3), rng.uniform(-2, 2, 3)
        body.set_state(q, qd)
        worst = 0.0
        for _ in range(steps):
            tau = rng.uniform(-tau_max, tau_max, 3)
            actuate(body, tau)
            s.step()
            q1, qd1, _ = body.state()
            worst = max(worst, np.abs(body.inverse_dynamics(q, qd, (qd1 - qd) / s.dt) - tau).max())
            q, qd = q1, qd1
    return worst

def test_urdf_helpers_and_limits():
    ixx, iyy, izz, *_ = U.box_inertia(1.2, (0.1, 0.2, 0.3))
    assert np.allclose((ixx, iyy, izz), (0.1 * (0.04 + 0.09), 0.1 * (0.01 + 0.09), 0.1 * (0.01 + 0.04)))
    cx = U.cylinder_inertia(2.0, 0.1, 0.6, "x")
    assert np.allclose(cx[:3], (0.01, 2.0 * (0.03 + 0.36) / 12, 2.0 * (0.03 + 0.36) / 12))
    with Session() as s:
        body = s.load(chain_text())
        assert body.n == 3 and body.names == ["j1", "j2", "j3"]
        assert np.allclose(body.lower, -2.0) and np.allclose(body.upper, 2.0)
        free = s.load(chain_text(limits=False), base_position=(1, 0, 0))
        assert np.all(free.lower > free.upper)  # continuous: PyBullet marks "no limit" so


def test_inertia_from_file_full_tensor():
    """Loaded mass, COM and full inertia tensor (products included) equal the URDF values."""
    with Session() as s:
        body = s.load(chain_text())
        assert np.allclose(body.link_masses(), [0.8, 0.5, 0.3])
        assert np.allclose(body.link_inertia(1), U.inertia_matrix(FULL_INERTIA), atol=1e-12)
        assert np.allclose(body.link_inertia(0), np.diag(U.box_inertia(0.8, (0.2, 0.04, 0.04))[:3]))
        assert np.allclose(s.client.getDynamicsInfo(body.id, 1)[3], (0.08, 0.01, 0.0))


def test_torque_control_matches_inverse_dynamics():
    """Motors off, no damping: ID(q_k, qd_k, (qd_{k+1}-qd_k)/dt) reproduces applied torques.

    Default link damping (0.04) or a live velocity motor would leave ~1e-2 N·m residuals.
    """
    worst = _worst_inverse_dynamics_residual(lambda body, tau: body.torque_control(tau), seed=0,
                                             steps=200, tau_max=2.0)
    assert worst < 1e-9


def test_external_torque_pairs_are_pure_joint_torques():
    """apply_joint_torques (±tau·axis on child/parent, world frame) acts exactly like a joint torque."""
    worst = _worst_inverse_dynamics_residual(lambda body, tau: body.apply_joint_torques(tau), seed=1,
                                             steps=100, tau_max=1.0)
    assert worst < 1e-8


def test_position_control_honours_max_velocity_and_arrives():
    with Session(dt=1e-3) as s:
        body = s.load(chain_text())
        target = [1.0, -0.8, 0.6]
        body.position_control(target, max_force=20.0, max_velocity=1.5, kp=0.05, kd=1.0)
        peak = 0.0
        for _ in range(2000):
            s.step()
            q, qd, tau = body.state()
            peak = max(peak, np.abs(qd).max())
        assert 1.4 < peak <= 1.5 + 1e-9
        assert np.allclose(q, target, atol=1e-4) and np.abs(qd).max() < 1e-4
        # holding still, the servo torque is the gravity torque
        assert np.allclose(tau, body.gravity(q), atol=1e-3)


def test_speed_clamp_raised():
    """Joint speed is no longer silently clamped at PyBullet's default 100 rad/s."""
    with Session(dt=1e-4, gravity=(0, 0, 0)) as s:
        body = s.load(chain_text(limits=False))
        body.set_state([0, 0, 0], [150.0, 0, 0])
        s.step()
        assert body.state()[1][0] > 140.0


def test_sessions_are_independent_and_close_on_error():
    with Session(gravity=(0, 0, 0)) as a, Session() as b:
        qa, qb = a.load(chain_text()), b.load(chain_text())
        q = [0.3, 0.5, -0.2]
        assert np.abs(qa.gravity(q)).max() < 1e-12
        assert np.abs(qb.gravity(q)).max() > 0.1
    client = None
    with pytest.raises(RuntimeError):
        with Session() as s:
            client = s.client
            raise RuntimeError("boom")
    assert client._client == -1  # disconnected


def test_recorder_builds_dataset():
    rec = Recorder(extras=("phase",))
    for k in range(5):
        rec.add(k * 0.1, (k, 0.0), (1.0, 2.0), (0.5, -0.5), (0.0, 1.0), phase=k % 2)
    ds = rec.dataset({"plant": "test"})
    assert ds.q.shape == (5, 2) and ds.qdd.shape == (5, 2) and ds.extras["phase"].tolist() == [0, 1, 0, 1, 0]
    assert np.allclose(ds.t, np.arange(5) * 0.1) and ds.meta == {"plant": "test"}


# ---------------------------------------------------------------- closed chains (LoopClosure)
from studylib.sim import LoopClosure  # noqa: E402


def five_bar_text():
    """An asymmetric planar five-bar tree: ground-l1-l2 and ground-l3-l4, tips to be joined."""
    base = U.Link("ground", 1.0)
    links = [U.Link("l1", 0.3, (0.05, 0.01, 0.0), (1e-4, 3e-4, 4e-4, 0, 0, 0)),
             U.Link("l2", 0.2, (0.09, -0.005, 0.0), (1e-4, 5e-4, 6e-4, 0, 0, 0)),
             U.Link("l3", 0.25, (0.04, 0.0, 0.0), (1e-4, 2e-4, 3e-4, 0, 0, 0)),
             U.Link("l4", 0.15, (0.1, 0.0, 0.0), (1e-4, 4e-4, 5e-4, 0, 0, 0))]
    joints = [U.Joint("a1", "ground", "l1", (-0.06, 0, 0), (0, 0, 2.0)),
              U.Joint("a2", "l1", "l2", (0.12, 0, 0), (0, 0, -1.4)),
              U.Joint("a3", "ground", "l3", (0.05, 0, 0), (0, 0, 1.1)),
              U.Joint("a4", "l3", "l4", (0.10, 0, 0), (0, 0, 1.3))]
    return U.chain_urdf("five_bar", [base] + links, joints)


def _closed_five_bar(s):
    body = s.load(five_bar_text())
    # tips: l2 at (0.2, 0, 0), l4 at (0.18, 0, 0) in their frames; close where they meet
    loop = LoopClosure(body, 3, (0.18, 0.0, 0.0), 1, (0.2, 0.0, 0.0), independent=(0, 2), rows=(0, 1))
    q = loop.solve([0.0, 0.3, 0.0, 0.5])
    body.set_state(q)
    return body, loop, q


def test_loop_closure_jacobian_matches_finite_differences():
    with Session(dt=1e-4) as s:
        body, loop, q = _closed_five_bar(s)
        assert loop.error() < 1e-10
        G = loop.jacobian(q)
        Gn = np.zeros_like(G)
        for j in range(4):
            for sign in (1.0, -1.0):
                dq = q.copy()
                dq[j] += sign * 1e-6
                body.set_state(dq)
                pa, pb = loop.points_world()
                Gn[:, j] += sign * (pa - pb)[:2] / 2e-6
        np.testing.assert_allclose(G, Gn, atol=1e-8)
        S = loop.velocity_map(q)
        assert np.abs(G @ S).max() < 1e-12  # velocities through S keep the loop closed


def test_loop_stays_closed_and_projected_model_reproduces_forces():
    """Random actuator torques on joints 0 and 2 plus a spring on the dependent joint 1, no
    damping: the loop stays closed (< 1e-6 m), and Sᵀ·τ_tree equals the projected model
    F_a = Sᵀ ID_tree(q, S q̇_a, S q̈_a + Ṡ q̇_a) at the measured q̈_a."""
    rng = np.random.default_rng(3)
    dt = 1e-4
    with Session(dt=dt) as s:
        body, loop, q = _closed_five_bar(s)
        worst_gap, worst_err, scale = 0.0, 0.0, 0.0
        tau_a = rng.uniform(-0.05, 0.05, 2)
        for k in range(3000):
            if k % 300 == 0:
                tau_a = rng.uniform(-0.05, 0.05, 2)
            q, qd, _ = body.state()
            tau = np.array([tau_a[0], -0.2 * (q[1] - 0.3), tau_a[1], 0.0])
            body.torque_control(tau)
            s.step()
            q1, qd1, _ = body.state()
            worst_gap = max(worst_gap, loop.error())
            if k % 100 == 50:
                ia = [0, 2]
                qdd_a = (qd1[ia] - qd[ia]) / dt
                _, F_a = loop.project(q, qd[ia], qdd_a)
                S = loop.velocity_map(q)
                worst_err = max(worst_err, np.abs(F_a - S.T @ tau).max())
                scale = max(scale, np.abs(S.T @ tau).max())
        assert worst_gap < 1e-6
        assert np.linalg.norm(qd) > 0.1  # it did move
        assert worst_err < 1e-3 * scale, (worst_err, scale)


def test_loop_closure_bad_arguments():
    with Session(dt=1e-4) as s:
        body = s.load(five_bar_text())
        with pytest.raises(ValueError, match="dependent"):
            LoopClosure(body, 3, (0.18, 0, 0), 1, (0.2, 0, 0), independent=(0,), rows=(0, 1))
        with pytest.raises(ValueError, match="independent"):
            LoopClosure(body, 3, (0.18, 0, 0), 1, (0.2, 0, 0), independent=(0, 7), rows=(0, 1))


def test_rigid_model_answers_one_state_or_rows_and_reopens_after_close():
    from studylib.sim import RigidModel

    calls = []
    model = RigidModel(chain_text(), dt=1e-3, setup=lambda session, body: calls.append(body.n))
    assert model.session is None, "nothing opened before the first query"
    rng = np.random.default_rng(1)
    Q, V, A = (rng.normal(size=(4, 3)) for _ in range(3))
    with Session() as s:
        body = s.load(chain_text())
        for i in range(4):
            np.testing.assert_array_equal(model.inverse_dynamics(Q[i], V[i], A[i]),
                                          body.inverse_dynamics(Q[i], V[i], A[i]))
            np.testing.assert_array_equal(model.mass_matrix(Q[i]), body.mass_matrix(Q[i]))
            np.testing.assert_array_equal(model.gravity(list(Q[i])), body.gravity(Q[i]))
    assert model.inverse_dynamics(Q, V, A).shape == (4, 3) and model.mass_matrix(Q).shape == (4, 3, 3)
    assert model.gravity(Q[0]).shape == (3,) and calls == [3], "setup runs once, after loading"
    before = model.gravity(Q)
    model.close()
    assert model.session is None
    np.testing.assert_array_equal(model.gravity(Q), before)
    assert calls == [3, 3]
    model.close()
