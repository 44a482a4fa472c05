"""Physics checks of the under-actuated 2R arm and of the shared per-step torque hook."""

import math

import numpy as np
import pytest

from studylib.plants.arm2r import (Arm2RParams, Arm2RPlant, _stick_slip_2, link_inertials,
                                   square_command)
from studylib.sim import Session, TorqueLoop, coulomb_viscous

P = Arm2RParams()


@pytest.fixture(scope="module")
def plant():
    return Arm2RPlant()


def random_q(n, seed=0):
    return np.random.default_rng(seed).uniform(-math.pi, math.pi, (n, 2))


def test_link_masses_from_the_tube_section():
    """30 × 30 × 2 mm aluminium: (0.03² − 0.026²)·2700 = 0.6048 kg/m."""
    (m1, x1, _), (m2, x2, i2) = link_inertials(P)
    assert m2 == pytest.approx(0.6048 * 0.35, rel=1e-12)
    assert m1 == pytest.approx(0.6048 * 0.40 + P.hub_mass, rel=1e-12)
    assert x2 == pytest.approx(0.175) and P.l1 / 2 < x1 < P.l1
    # hollow square tube about its centre: izz = m (l² + a² + a_i²) / 12
    assert i2[2] == pytest.approx(m2 * (0.35 ** 2 + 0.03 ** 2 + 0.026 ** 2) / 12, rel=1e-12)


def test_mass_matrix_equals_closed_form(plant):
    """PyBullet's M(q) of the loaded URDF = section 2's m11, m12, m22 from c1, c2, c3."""
    with Session() as s:
        body = s.load(plant.urdf)
        for q in random_q(20):
            np.testing.assert_allclose(body.mass_matrix(q), plant.model.mass_matrix(q), rtol=1e-10, atol=1e-12)
    # and the constants are the textbook ones (c1 includes the reflected rotor inertia)
    (m1, r1, i1), (m2, r2, i2) = link_inertials(P)
    assert plant.model.c3 == pytest.approx(m2 * P.l1 * r2)
    assert plant.model.c1 == pytest.approx(m1 * r1 ** 2 + i1[2] + m2 * P.l1 ** 2)
    assert P.reflected_inertia == pytest.approx(2e-6 * 100 ** 2)


def test_inverse_dynamics_equals_closed_form(plant):
    """M(q) qdd + h(q, qd) with h1 = −c3(2qd1qd2 + qd2²) sin q2, h2 = c3 qd1² sin q2; no gravity in the plane."""
    rng = np.random.default_rng(1)
    with Session() as s:
        body = s.load(plant.urdf)
        worst = scale = 0.0
        for q in random_q(20, seed=2):
            qd, qdd = rng.uniform(-5, 5, 2), rng.uniform(-20, 20, 2)
            tau = body.inverse_dynamics(q, qd, qdd)
            worst = max(worst, np.abs(tau - plant.model.inverse_dynamics(q, qd, qdd)).max())
            scale = max(scale, np.abs(plant.model.h(q, qd)).max())
    assert worst < 1e-10 and scale > 0.1  # the Coriolis/centripetal terms are exercised


def test_energy_conserved_without_friction(plant):
    """Free motion, no friction, no torque: ½qdᵀM(q)qd stays; the drift is first order in dt."""
    def drift(dt):
        pl = Arm2RPlant(Arm2RParams(dt=dt))
        with Session(dt=dt) as s:
            body, loop = pl.open(s, (0.3, 0.5), (2.0, -3.0), friction=False)
            q, qd, _ = loop.read()
            E0 = pl.model.energy(q, qd)
            worst = 0.0
            for _ in range(int(round(1.0 / dt))):
                q, qd, _ = loop.step(q, qd, 0.0)
                worst = max(worst, abs(pl.model.energy(q, qd) - E0))
        return worst / E0

    coarse, fine = drift(1e-3), drift(2.5e-4)
    assert coarse < 0.02 and fine < 0.35 * coarse


def test_motor_law_linear_and_saturated(plant):
    k = P.efficiency * P.gear_ratio * P.k_t * P.k_amp
    assert plant.motor_torque(0.2) == pytest.approx(0.2 * k)
    assert plant.motor_torque(-0.2) == pytest.approx(-0.2 * k)
    assert plant.motor_torque(100.0) == pytest.approx(P.u_max * k)
    law = plant.law()
    assert law((0.0, 0.0), (2.0, -1.0), 0.1) == pytest.approx((0.1 * k - P.b[0] * 2.0, P.b[1] * 1.0))


def _run_constant_torque(plant, u, q0, steps=50):
    with Session(dt=P.dt) as s:
        body, loop = plant.open(s, q0)
        q, qd, _ = loop.read()
        rows = []
        for _ in range(steps):
            q1, qd1, fric = loop.step(q, qd, u)
            rows.append((q, qd, fric, qd1))
            q, qd = q1, qd1
    return rows


@pytest.mark.parametrize("q2", [0.0, 1.2, -2.0])
def test_passive_joint_sticks_below_friction_and_slides_above(plant, q2):
    """From rest, joint 1 driven at constant torque. With joint 2 locked the arm is one rigid body:
    qdd1 = (tau − F1)/M11 and joint 2's friction must supply m21·qdd1 (+ h2). Below F2 the passive
    joint holds and its friction motor reports exactly that torque; above F2 it slides and the
    friction is ±F2."""
    m = plant.model
    k = P.torque_per_volt
    m11 = m.mass_matrix((0.0, q2))[0, 0]
    for ratio, sticks in ((0.6, True), (1.6, False)):
        tau = P.F[0] + ratio * P.F[1] * m11 / (m.c2 + m.c3 * math.cos(q2))
        u = tau / k
        rows = _run_constant_torque(plant, u, (0.0, q2), steps=30)
        q_end, qd_end = rows[-1][0], rows[-1][1]
        if sticks:
            assert abs(q_end[1] - q2) < 1e-9 and abs(qd_end[1]) < 1e-9
            qdd1 = (tau - P.F[0] - P.b[0] * qd_end[0]) / m11
            need = m.holding_torque((0.0, q2), qd_end, qdd1)
            assert abs(need) < P.F[1]
            assert abs(rows[-1][2][1]) == pytest.approx(abs(need), rel=2e-2)
        else:
            assert abs(qd_end[1]) > 1e-3 and abs(q_end[1] - q2) > 1e-5
            assert abs(rows[-1][2][1]) == pytest.approx(P.F[1], rel=1e-6)
        assert qd_end[0] > 0


def test_active_joint_stuck_below_its_coulomb_level(plant):
    rows = _run_constant_torque(plant, 0.8 * P.F[0] / P.torque_per_volt, (0.0, 0.5))
    np.testing.assert_allclose(rows[-1][0], (0.0, 0.5), atol=1e-9)
    assert abs(rows[-1][2][0]) == pytest.approx(0.8 * P.F[0], rel=1e-3)


def test_stick_slip_solver_hand_cases():
    M = (0.1, 0.02, 0.01)
    assert _stick_slip_2(*M, 0.001, -0.0005, 0.002, 0.001) == (0.0, 0.0)
    v1, v2 = _stick_slip_2(*M, 0.05, 0.0, 0.002, 1.0)          # joint 2 held by a large friction
    assert v2 == 0.0 and v1 == pytest.approx((0.05 - 0.002) / 0.1)
    v1, v2 = _stick_slip_2(*M, 0.05, 0.03, 0.0, 0.0)           # no friction: plain M⁻¹p
    np.testing.assert_allclose(np.linalg.solve([[0.1, 0.02], [0.02, 0.01]], [0.05, 0.03]), (v1, v2))


def test_closed_form_simulation_reproduces_pybullet(plant):
    """Eqs. 2-3 with eq. 4's set-valued friction, stepped as PyBullet does, follow the plant
    through stick and slip (the exact-parameter physics predictor)."""
    t = np.arange(3000) * P.dt
    u = square_command(t, 0.15, 2.0)
    ds = plant.dataset(u, progress=False)
    Q, V = plant.model.simulate(plant.motor_torque(u), (0.0, 0.0), (0.0, 0.0), P.dt)
    q_model = Q[:-1][::P.sample_every]
    assert np.abs(ds.extras["q_true"] - q_model).max() < 1e-7  # measured ~1e-11 rad
    stuck = np.abs(ds.qd[:, 1]) < 1e-9
    assert 0.1 < stuck.mean() < 0.9, "the run has both sticking and sliding of the passive joint"
    worse = plant.model.scaled(friction=1.2).simulate(plant.motor_torque(u), (0, 0), (0, 0), P.dt)[0]
    assert np.abs(worse[:-1][::P.sample_every] - q_model).max() > 1e-3


def test_torque_session_follows_the_closed_form_model_and_ignores_the_passive_torque(plant):
    """The stepper of the shared PD loop is the plant of :meth:`dataset`: a joint-1 torque sequence
    from a moving start gives eqs. 2-3's motion through stick and slip, whatever is asked of joint 2
    (it has no motor), and ``model_torque`` along that motion returns the torque applied (column 0)
    and 0 on the passive joint wherever both joints keep their direction through the step."""
    t = np.arange(3000) * P.dt
    tau = plant.motor_torque(square_command(t, 0.15, 2.0))
    Q, V = plant.model.simulate(tau, (0.3, -0.2), (0.5, 0.0), P.dt)
    qs = []
    with plant.torque_session() as s:
        q, _ = s.reset((0.3, -0.2), (0.5, 0.0))
        for k in range(len(tau)):
            qs.append(q)
            q, _ = s.step([tau[k], 10.0])
    assert np.abs(np.array(qs) - Q[:-1]).max() < 1e-9  # measured ~2e-14 rad
    stuck = np.abs(V[:, 1]) < 1e-9
    assert 0.1 < stuck.mean() < 0.9, "the run has both sticking and sliding of the passive joint"
    qdd = (V[1:] - V[:-1]) / P.dt
    moving = np.all((np.abs(V[:-1]) > 1e-3) & (np.sign(V[1:]) == np.sign(V[:-1])), axis=1)
    assert moving.mean() > 0.3
    mt = plant.model_torque(Q[:-1][moving], V[:-1][moving], qdd[moving])
    np.testing.assert_allclose(mt[:, 0], tau[moving], atol=1e-9)
    np.testing.assert_allclose(mt[:, 1], 0.0, atol=1e-9)


def test_dataset_layout_and_encoders(plant):
    t = np.arange(1000) * P.dt
    ds = plant.dataset(square_command(t, 0.15, 1.0), progress=False)
    assert len(ds) == 100 and ds.n_joints == 2
    np.testing.assert_allclose(np.diff(ds.t), P.dt * P.sample_every)
    assert np.all(ds.tau[:, 1] == 0.0)
    np.testing.assert_allclose(ds.tau[:, 0], P.torque_per_volt * ds.extras["u"])
    res = 2 * np.pi / P.counts[0]
    assert np.abs(ds.q - ds.extras["q_true"]).max() <= res / 2 + 1e-15
    np.testing.assert_allclose(ds.q / res, np.round(ds.q / res), atol=1e-9)
    assert np.abs(ds.extras["friction"]).max(axis=0) == pytest.approx(P.F, rel=1e-6)


def test_square_command_starts_a_quarter_period_high():
    t = np.arange(0, 8, 0.01)
    u = square_command(t, 0.2, 4.0)
    assert np.all(u[t < 0.99] == 0.2) and np.all(u[(t > 1.01) & (t < 2.99)] == -0.2)
    assert u.mean() == pytest.approx(0.0, abs=0.01)


def test_snapshot(plant):
    img = plant.snapshot(width=160, height=120)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.reshape(-1, 3).std(axis=0).max() > 20
    assert not np.array_equal(img, plant.snapshot((0.0, 0.0), width=160, height=120))


# -- the shared hook -------------------------------------------------------------------------------
def test_torque_loop_external_pairs_equal_motor_torques():
    """The same friction law applied as TORQUE_CONTROL and as external torque pairs about the
    world axes gives the same motion (a horizontal 2R: both axes are z)."""
    urdf = Arm2RPlant().urdf
    law = coulomb_viscous((0.05, 0.02), (0.1, 0.03), 0.1)
    out = []
    for mode in ("motor", "external"):
        with Session() as s:
            body = s.load(urdf)
            body.set_state([0.2, -0.4], [3.0, -2.0])
            loop = TorqueLoop(s, body, law, apply=mode, axes=lambda q: ((0.0, 0.0, 1.0), (0.0, 0.0, 1.0)))
            q, qd, _ = loop.read()
            for _ in range(300):
                q, qd, _ = loop.step(q, qd)
            out.append(np.array(q + qd))
    np.testing.assert_allclose(out[0], out[1], atol=1e-9)
    assert np.abs(out[0][2:]).max() < 2.5  # friction took energy out


def test_torque_loop_rejects_bad_modes():
    with Session() as s:
        body = s.load(Arm2RPlant().urdf)
        with pytest.raises(ValueError):
            TorqueLoop(s, body, lambda q, qd, u: (0.0, 0.0), apply="magic")
        with pytest.raises(ValueError):
            TorqueLoop(s, body, lambda q, qd, u: (0.0, 0.0), apply="external")


def test_urdf_inertia_loaded(plant):
    (m1, x1, i1), (m2, x2, i2) = link_inertials(P)
    with Session() as s:
        body = s.load(plant.urdf)
        np.testing.assert_allclose(body.link_masses(), [m1, m2])
        np.testing.assert_allclose(np.diag(body.link_inertia(1)), i2, rtol=1e-9)
        np.testing.assert_allclose(np.diag(body.link_inertia(0)), i1, rtol=1e-9)


def test_encoders_measure_through_the_shared_sensor_model():
    """Issue 16: the logged angles are the true ones rounded by the encoders' shared Sensor (a
    step of 2π / counts, nothing else), within half a step of the truth."""
    from studylib.sensors import quantise

    pl = Arm2RPlant()
    sensor = pl.encoder_sensor()
    np.testing.assert_allclose(sensor.resolution, 2 * np.pi / np.array(pl.params.counts))
    assert not sensor.noise_std and sensor.saturation is None and not sensor.offset_std
    u = 3.0 * np.sign(np.sin(np.arange(600) * 2 * np.pi / 300))
    ds = pl.dataset(u, progress=False)
    q_true = ds.extras["q_true"]
    np.testing.assert_array_equal(ds.q, quantise(q_true, sensor.resolution))
    assert np.all(np.abs(ds.q - q_true) <= np.asarray(sensor.resolution) / 2 + 1e-15)
    assert np.any(ds.q != q_true)
