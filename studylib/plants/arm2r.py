"""An under-actuated horizontal 2R arm with joint friction (study 03): the passive joint is moved
only by the dynamic coupling of the active one.

The paper's robot (section 3) is a two-link arm in a horizontal plane, links of square aluminium
beam (l1 = 0.40 m, l2 = 0.35 m); joint 1 is driven by a DC motor through a 100:1 gearbox, joint 2
is passive, each joint carries an encoder. Its equations of motion with Coulomb plus viscous
friction are eqs. 1-4. Here:

* the links are 30 × 30 × 2 mm aluminium tubes; link 1 also carries the elbow hub (bearings,
  shaft and the passive joint's encoder) at its far end. The rotor's inertia reflected through
  the gearbox (J_rotor·N²) is part of link 1's inertia about the vertical axis;
* the motor law is linear, as the paper's voltage-torque graph: a current amplifier gives
  i = k_amp·u, the motor k_t·i, the gearbox multiplies by N with efficiency eta, so the joint
  torque is tau = eta·N·k_t·k_amp·u (the recorded torque). The gearbox's and bearings' remaining
  losses are joint 1's Coulomb F1 and viscous b1 friction;
* Coulomb friction is exact (set-valued, eq. 4) through velocity motors with target 0 and maximum
  force F_i (:func:`studylib.sim.coulomb_motors`); viscous friction -b_i·qd_i and the motor torque
  are applied each step by :class:`studylib.sim.TorqueLoop`;
* encoders quantise each angle to ``counts`` per revolution (1024 lines in quadrature).

Units: q rad, qd rad/s, tau N·m, u V, t s. Angles: q1 of link 1 from the x axis, q2 of link 2
relative to link 1 (0 = stretched out), both about the vertical z axis; gravity along -z does no
work, as in the paper's model.
"""

from __future__ import annotations

import json
import math
import time as _time
from dataclasses import asdict, dataclass

import numpy as np

from .. import urdf as U
from ..progress import tqdm
from ..sensors import Sensor, quantise
from ..sim import Recorder, Session, TorqueLoop, coulomb_motors
from ..dataset import Dataset


@dataclass
class Arm2RParams:
    """Physical parameters of the simulated under-actuated arm.

    Links (section 3): l1, l2 m; square tube of outer side ``section`` m and wall ``wall`` m, of
    aluminium ``density`` kg/m³ (30 × 30 × 2 mm: 0.605 kg/m, link masses 0.242 and 0.212 kg).
    hub_mass kg, hub_radius m: the elbow hub on link 1's end (a solid cylinder about z).
    Motor and gearbox: gear_ratio N (100:1), efficiency eta, k_t N·m/A, amplifier k_amp A/V,
    rotor inertia kg·m² (reflected to the joint as J_rotor·N²), u_max V (command saturation).
    Friction per joint (eqs. 2-3): Coulomb F N·m, viscous b N·m·s/rad. The passive joint's F2 is
    a pair of small ball bearings and the encoder; joint 1's F1, b1 are the gearbox's losses seen
    at its output.  counts: encoder counts per revolution.  dt: s, simulation step;
    sample_every: steps between logged samples (the data-acquisition rate is 1/(dt·sample_every)).
    """

    l1: float = 0.40
    l2: float = 0.35
    section: float = 0.030
    wall: float = 0.002
    density: float = 2700.0
    hub_mass: float = 0.15
    hub_radius: float = 0.02
    gear_ratio: float = 100.0
    efficiency: float = 0.8
    k_t: float = 0.0385
    k_amp: float = 1.0
    rotor_inertia: float = 2.0e-6
    u_max: float = 5.0
    F: tuple = (0.25, 0.05)
    b: tuple = (0.05, 0.005)
    counts: tuple = (4096, 4096)
    dt: float = 1e-3
    sample_every: int = 10

    # -- derived quantities -------------------------------------------------------------------------
    @property
    def torque_per_volt(self) -> float:
        """The linear motor law's gain at the joint, N·m/V: eta·N·k_t·k_amp."""
        return self.efficiency * self.gear_ratio * self.k_t * self.k_amp

    @property
    def reflected_inertia(self) -> float:
        """The rotor's inertia seen at joint 1, kg·m²: J_rotor·N²."""
        return self.rotor_inertia * self.gear_ratio ** 2

    def tube_mass(self, length: float) -> float:
        a, ai = self.section, self.section - 2 * self.wall
        return self.density * length * (a * a - ai * ai)


def _tube_inertia(P: Arm2RParams, length: float):
    """(mass, (ixx, iyy, izz)) of a square tube along x about its centre: outer box minus inner."""
    a, ai = P.section, P.section - 2 * P.wall
    m_o, m_i = P.density * length * a * a, P.density * length * ai * ai
    outer, inner = U.box_inertia(m_o, (length, a, a)), U.box_inertia(m_i, (length, ai, ai))
    return m_o - m_i, tuple(o - i for o, i in zip(outer[:3], inner[:3]))


def link_inertials(P: Arm2RParams):
    """Mass (kg), COM x (m, along the link from its joint) and inertia (ixx, iyy, izz) kg·m² about
    the COM of link 1 (tube + elbow hub + reflected rotor) and link 2 (tube)."""
    m_t, (ixx, iyy, izz) = _tube_inertia(P, P.l1)
    m_h = P.hub_mass
    m1 = m_t + m_h
    x1 = (m_t * P.l1 / 2 + m_h * P.l1) / m1
    d_t, d_h = P.l1 / 2 - x1, P.l1 - x1
    i_hub = 0.5 * m_h * P.hub_radius ** 2
    J = P.reflected_inertia
    izz1 = izz + m_t * d_t ** 2 + i_hub + m_h * d_h ** 2 + J
    iyy1 = iyy + m_t * d_t ** 2 + i_hub / 2 + m_h * d_h ** 2 + J / 2  # a disc: izz = 2·ixx
    ixx1 = ixx + i_hub / 2 + J / 2
    m2, i2 = _tube_inertia(P, P.l2)
    return (m1, x1, (ixx1, iyy1, izz1)), (m2, P.l2 / 2, i2)


def arm_urdf(P: Arm2RParams) -> str:
    """URDF text: a pedestal (motor and gearbox), link 1 on joint 1, link 2 stacked on its end."""
    (m1, x1, i1), (m2, x2, i2) = link_inertials(P)
    a = P.section
    base = U.Link("pedestal", 2.0, (0.0, 0.0, -0.06), U.box_inertia(2.0, (0.1, 0.1, 0.12)),
                  [U.Shape("box", (0.10, 0.10, 0.10), (0.0, 0.0, -0.07), colour="dark"),
                   U.Shape("cylinder", (0.025, 0.04), (0.0, 0.0, -0.01), colour="grey")])
    link1 = U.Link("link1", m1, (x1, 0.0, 0.0), i1 + (0.0, 0.0, 0.0),
                   [U.Shape("box", (P.l1 + a, a, a), (P.l1 / 2, 0.0, a / 2), colour="grey"),
                    U.Shape("cylinder", (P.hub_radius, a), (P.l1, 0.0, a + a / 2), colour="blue")])
    link2 = U.Link("link2", m2, (x2, 0.0, 0.0), i2 + (0.0, 0.0, 0.0),
                   [U.Shape("box", (P.l2 + a, a, a), (P.l2 / 2, 0.0, a / 2), colour="orange")])
    joints = [U.Joint("active", "pedestal", "link1", (0.0, 0.0, 0.0), axis=(0, 0, 1),
                      effort=1e3, velocity=1e3),
              U.Joint("passive", "link1", "link2", (P.l1, 0.0, 2 * a), axis=(0, 0, 1),
                      effort=1e3, velocity=1e3)]
    return U.chain_urdf("underactuated_2r", [base, link1, link2], joints)


# -- the closed-form model of section 2 ------------------------------------------------------------
@dataclass(frozen=True)
class Arm2RModel:
    """Eqs. 1-4 in closed form: c1 = m1 r1² + m2 l1² + I1 (here with the reflected rotor inertia
    in I1), c2 = m2 r2² + I2, c3 = m2 l1 r2; friction F (2,), b (2,)."""

    c1: float
    c2: float
    c3: float
    F: tuple
    b: tuple

    @classmethod
    def from_params(cls, P: Arm2RParams) -> "Arm2RModel":
        (m1, r1, i1), (m2, r2, i2) = link_inertials(P)
        return cls(c1=m1 * r1 ** 2 + m2 * P.l1 ** 2 + i1[2], c2=m2 * r2 ** 2 + i2[2],
                   c3=m2 * P.l1 * r2, F=tuple(P.F), b=tuple(P.b))

    def scaled(self, inertia: float = 1.0, friction: float = 1.0) -> "Arm2RModel":
        """The same model with every c_i times ``inertia`` and every F_i, b_i times ``friction``."""
        return Arm2RModel(self.c1 * inertia, self.c2 * inertia, self.c3 * inertia,
                          tuple(f * friction for f in self.F), tuple(v * friction for v in self.b))

    def mass_matrix(self, q) -> np.ndarray:
        """M(q): (2, 2) or (N, 2, 2) kg·m² (m11 = c1 + c2 + 2c3 cos q2, m12 = c2 + c3 cos q2, m22 = c2)."""
        q = np.asarray(q, dtype=float)
        c = np.cos(q[..., 1])
        m11, m12 = self.c1 + self.c2 + 2 * self.c3 * c, self.c2 + self.c3 * c
        M = np.empty(q.shape[:-1] + (2, 2))
        M[..., 0, 0], M[..., 0, 1], M[..., 1, 0], M[..., 1, 1] = m11, m12, m12, self.c2
        return M

    def h(self, q, qd) -> np.ndarray:
        """Centripetal and Coriolis terms (…, 2) N·m: h1 = -c3(2 qd1 qd2 + qd2²) sin q2, h2 = c3 qd1² sin q2."""
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        s = np.sin(q[..., 1])
        return np.stack([-self.c3 * (2 * qd[..., 0] * qd[..., 1] + qd[..., 1] ** 2) * s,
                         self.c3 * qd[..., 0] ** 2 * s], axis=-1)

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """M(q) qdd + h(q, qd) (…, 2) N·m, without friction."""
        return np.einsum("...ij,...j->...i", self.mass_matrix(q), np.asarray(qdd, dtype=float)) + self.h(q, qd)

    def holding_torque(self, q, qd, qdd1) -> np.ndarray:
        """Torque (…,) N·m the passive joint's friction must supply to keep link 2 locked
        (qd2 = qdd2 = 0) while joint 1 accelerates at qdd1: m21·qdd1 + h2. It sticks if |·| ≤ F2."""
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        return (self.c2 + self.c3 * np.cos(q[..., 1])) * qdd1 + self.c3 * qd[..., 0] ** 2 * np.sin(q[..., 1])

    def energy(self, q, qd) -> np.ndarray:
        """Kinetic energy ½ qdᵀ M(q) qd (J); the whole energy in a horizontal plane."""
        qd = np.asarray(qd, dtype=float)
        return 0.5 * np.einsum("...i,...ij,...j->...", qd, self.mass_matrix(q), qd)

    def simulate(self, tau1, q0, qd0, dt: float, progress: bool = False, desc: str = "eqs. 2-3"):
        """Integrate eqs. 2-3 with the set-valued SGN of eq. 4 from (q0, qd0) under the joint-1
        torque sequence ``tau1`` (K,) N·m, one value a step of ``dt`` s.

        Time stepping as PyBullet does it (semi-implicit Euler, friction as velocity-level
        constraints): per step, v⁺ minimises ½v⁺ᵀMv⁺ − pᵀv⁺ + dt·Σ F_i|v⁺_i| with
        p = M v + dt(τ − h − b∘v), found exactly among the nine stick/slip cases; q⁺ = q + dt v⁺.
        Returns q, qd: (K + 1, 2) arrays (row 0 the initial state).
        """
        c1, c2, c3 = self.c1, self.c2, self.c3
        F1, F2 = self.F
        b1, b2 = self.b
        q1, q2 = (float(v) for v in q0)
        v1, v2 = (float(v) for v in qd0)
        taus = np.asarray(tau1, dtype=float).tolist()
        Q, V = [(q1, q2)], [(v1, v2)]
        cos, sin = math.cos, math.sin
        for tau in tqdm(taus, desc=desc, disable=not progress, mininterval=1.0):
            c, s = cos(q2), sin(q2)
            m11, m12, m22 = c1 + c2 + 2 * c3 * c, c2 + c3 * c, c2
            h1 = -c3 * (2 * v1 * v2 + v2 * v2) * s
            h2 = c3 * v1 * v1 * s
            p1 = m11 * v1 + m12 * v2 + dt * (tau - h1 - b1 * v1)
            p2 = m12 * v1 + m22 * v2 + dt * (-h2 - b2 * v2)
            v1, v2 = _stick_slip_2(m11, m12, m22, p1, p2, dt * F1, dt * F2)
            q1 += dt * v1
            q2 += dt * v2
            Q.append((q1, q2))
            V.append((v1, v2))
        return np.array(Q), np.array(V)


def _stick_slip_2(m11, m12, m22, p1, p2, g1, g2):
    """The v = (v1, v2) with M v = p − (g1 s1, g2 s2), s_i ∈ SGN(v_i) (eq. 4), M 2×2 SPD.

    The unique minimiser of ½vᵀMv − pᵀv + g1|v1| + g2|v2|: try both joints stuck, one stuck and
    the other sliding either way, then both sliding; return the first consistent case."""
    # both stuck: friction impulses f = p must lie inside the friction boxes
    if abs(p1) <= g1 and abs(p2) <= g2:
        return 0.0, 0.0
    # joint 1 stuck (v1 = 0), joint 2 slides: m22 v2 = p2 − g2 s2
    for s2 in (1.0, -1.0):
        v2 = (p2 - g2 * s2) / m22
        if v2 * s2 > 0 and abs(p1 - m12 * v2) <= g1:
            return 0.0, v2
    # joint 2 stuck, joint 1 slides
    for s1 in (1.0, -1.0):
        v1 = (p1 - g1 * s1) / m11
        if v1 * s1 > 0 and abs(p2 - m12 * v1) <= g2:
            return v1, 0.0
    det = m11 * m22 - m12 * m12
    for s1 in (1.0, -1.0):
        for s2 in (1.0, -1.0):
            r1, r2 = p1 - g1 * s1, p2 - g2 * s2
            v1, v2 = (m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det
            if v1 * s1 > 0 and v2 * s2 > 0:
                return v1, v2
    raise ArithmeticError("no consistent stick/slip case (M not positive definite?)")


# -- the excitation --------------------------------------------------------------------------------
def square_command(t, amplitude: float, period: float, phase: float = 0.25):
    """The paper's Fig. 3 signal: a square wave of ±amplitude V and ``period`` s, starting
    ``phase`` of a period into its high half (0.25: a quarter period high, then alternating
    halves, so that the arm swings back and forth instead of drifting one way)."""
    from ..trajectories import square_wave

    return square_wave(np.asarray(t, dtype=float) + phase * period, period, amplitude)


# -- the plant -------------------------------------------------------------------------------------
class Arm2RPlant:
    """The simulated under-actuated arm: square-wave runs recorded like the paper's (Fig. 6) and
    its closed-form model (``model``, eqs. 1-4).

    ``dataset(u)`` drives joint 1 with the command ``u`` (K,) V, one value per step of dt.
    """

    n_joints = 2

    def __init__(self, params: Arm2RParams | None = None):
        self.params = params if params is not None else Arm2RParams()
        self.urdf = arm_urdf(self.params)
        self.model = Arm2RModel.from_params(self.params)
        self.last_run: dict = {}

    # -- laws applied every step ---------------------------------------------------------------------
    def motor_torque(self, u):
        """Joint torque (N·m) of the linear motor law for command u (V), saturated at ±u_max."""
        P = self.params
        return P.torque_per_volt * np.clip(u, -P.u_max, P.u_max)

    def law(self):
        """The per-step law for :class:`~studylib.sim.TorqueLoop`: (motor torque − b1 qd1, −b2 qd2);
        the Coulomb parts are the friction motors'."""
        P = self.params
        k, umax = float(P.torque_per_volt), float(P.u_max)
        b1, b2 = (float(v) for v in P.b)

        def law(q, qd, u):
            u = umax if u > umax else (-umax if u < -umax else u)
            return (k * u - b1 * qd[0], -b2 * qd[1])

        return law

    def open(self, session: Session, q0=(0.0, 0.0), qd0=(0.0, 0.0), friction: bool = True):
        """Load the arm into ``session`` at (q0, qd0); returns (body, loop). ``friction=False``
        leaves out both Coulomb and viscous friction (for energy checks)."""
        body = session.load(self.urdf)
        body.set_state(list(q0), list(qd0))
        if friction:
            coulomb_motors(body, self.params.F)
            law = self.law()
        else:
            k = float(self.params.torque_per_volt)
            law = lambda q, qd, u: (k * u, 0.0)  # noqa: E731
        return body, TorqueLoop(session, body, law, apply="motor")

    def encoder_sensor(self) -> Sensor:
        """The two encoders as a shared :class:`~studylib.sensors.Sensor`: a step of 2π / counts a
        joint and nothing else. The paper names one encoder a joint read by a QUANSER card but not
        its counts, so ``counts`` is the project's choice (a 1024-line quadrature encoder); it
        gives no noise, offset or rate."""
        return Sensor(resolution=tuple(2 * np.pi / np.asarray(self.params.counts, dtype=float)),
                      source="counts: project assumption (the paper names no encoder resolution)")

    def encoder(self, q) -> np.ndarray:
        """Angles (…, 2) rad as the encoders read them: rounded to 2π / counts (the shared
        :func:`studylib.sensors.quantise` at :meth:`encoder_sensor`'s step)."""
        return quantise(q, self.encoder_sensor().resolution)

    # -- torque control (closed loop, any feedforward) ----------------------------------------------
    def mass_matrix(self, q) -> np.ndarray:
        """M(q): (2, 2) or (N, 2, 2) kg·m², the closed-form model's (eq. 1)."""
        return self.model.mass_matrix(q)

    def model_torque(self, q, qd, qdd) -> np.ndarray:
        """The plant's exact joint torques for a motion, (…, 2) N·m: M(q) qdd + h(q, qd) plus what
        its friction takes, b·qd + F·sign(qd) (eqs. 1-4; at rest the Coulomb part is whatever holds
        the joint, taken as 0). Column 0 is what the motor must supply; column 1 is the torque the
        passive joint would need, which is 0 along any motion the arm can make on its own, so it
        measures how far a motion is from one the arm can follow."""
        qd = np.asarray(qd, dtype=float)
        return (self.model.inverse_dynamics(q, qd, qdd) + np.asarray(self.params.b) * qd
                + np.asarray(self.params.F) * np.sign(qd))

    def torque_session(self) -> "Arm2RTorqueSession":
        """A stepper for closed-loop runs (``studylib.control.track``): joint 1 driven through the
        motor law of :meth:`law` (so saturated at ±u_max), the friction of :meth:`open` acting on
        both joints; joint 2 has no motor. Close it, or use it as a context manager."""
        return Arm2RTorqueSession(self)

    # -- data collection -----------------------------------------------------------------------------
    def dataset(self, u, q0=(0.0, 0.0), progress: bool = True, desc: str = "2R arm") -> Dataset:
        """Run the arm from rest at q0 under the command ``u`` (K,) V (one value a step).

        Logs every ``sample_every`` steps (row 0 is t = 0): q the encoder angles, qd the true
        rates, tau (N, 2) = (motor torque of the linear law, 0: joint 2 is passive); extras
        "u" the command V, "q_true" the unquantised angles, "friction" (N, 2) the Coulomb
        torque the friction motors applied on the step from that sample (N·m).
        """
        P = self.params
        cmd = np.clip(np.asarray(u, dtype=float).reshape(-1), -P.u_max, P.u_max).tolist()
        every = int(P.sample_every)
        rec = Recorder(extras=("u", "q_true", "friction"))
        t_start = _time.perf_counter()
        k_tau = float(P.torque_per_volt)
        with Session(dt=P.dt, gravity=(0.0, 0.0, -9.81)) as session:
            body, loop = self.open(session, q0)
            q, qd, _ = loop.read()
            n = len(cmd)
            for k in tqdm(range(n), desc=desc, disable=not progress, mininterval=1.0):
                uk = cmd[k]
                q1, qd1, fric = loop.step(q, qd, uk)
                if k % every == 0:
                    rec.add(k * P.dt, q, qd, (k_tau * uk, 0.0), u=uk, q_true=q, friction=fric)
                q, qd = q1, qd1
        wall = _time.perf_counter() - t_start
        self.last_run = {"steps": n, "wall_s": wall, "steps_per_s": n / max(wall, 1e-9)}
        ds = rec.dataset()
        ds.q = self.encoder_sensor().measure(ds.q, 1.0 / (P.dt * every))
        meta = {"plant": "Arm2RPlant", "params": asdict(P), "n_steps": n, "q0": list(q0)}
        ds.meta = json.loads(json.dumps(meta))
        return ds

    # -- pictures --------------------------------------------------------------------------------------
    def snapshot(self, q=(0.6, -1.1), width: int = 480, height: int = 360) -> np.ndarray:
        """RGB image (height, width, 3) uint8 of the arm at q (2,) rad."""
        with Session(dt=self.params.dt) as session:
            body = session.load(self.urdf)
            body.set_state(list(q))
            return session.snapshot(target=(0.3, 0.12, 0.0), width=width, height=height,
                                    distance=0.75, yaw=15.0, pitch=-40.0)


class Arm2RTorqueSession:
    """The arm under torque control, one dt a ``step``: the stepper of ``studylib.control``.

    ``reset(q, qd)`` sets the state; ``step(tau)`` takes (tau1, tau2) N·m, sends tau1 to joint 1
    as the command u = tau1 / torque_per_volt of the plant's own motor law (saturated at ±u_max,
    viscous friction −b·qd on both joints, exact Coulomb friction by the friction motors, as
    :meth:`Arm2RPlant.dataset`), ignores tau2 (joint 2 is passive: nothing can apply it) and
    returns the new (q, qd) as tuples. The caller logs what it commands.
    """

    def __init__(self, plant: Arm2RPlant):
        self.params = plant.params
        self._k = float(plant.params.torque_per_volt)
        self._session = Session(dt=plant.params.dt, gravity=(0.0, 0.0, -9.81))
        self._body, self._loop = plant.open(self._session)
        self._state = self._loop.read()[:2]

    def reset(self, q, qd=None):
        """Put the arm at q (2,) rad with velocity qd (2,) rad/s (default 0); returns (q, qd)."""
        self._body.set_state(list(q), None if qd is None else list(qd))
        coulomb_motors(self._body, self.params.F)
        self._state = self._loop.read()[:2]
        return self._state

    def step(self, tau):
        """Apply tau[0] N·m at joint 1 for one step (tau[1] is ignored); returns the new (q, qd)."""
        q, qd, _ = self._loop.step(*self._state, float(tau[0]) / self._k)
        self._state = (q, qd)
        return q, qd

    def close(self) -> None:
        self._session.close()

    def __enter__(self) -> "Arm2RTorqueSession":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
