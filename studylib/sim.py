"""The PyBullet session every plant uses: DIRECT connection, bodies, control, dynamics, snapshots.

Pitfalls handled here (see shared/notes/pybullet.md): inertia is always taken from the URDF,
default link damping is zeroed, default velocity motors are disabled, the 100 rad/s joint speed
clamp is raised, the solver runs 50 iterations with zero residual threshold, and every dynamics
call gets Python lists (numpy arrays segfault them).

Units: q rad, qd rad/s, qdd rad/s², tau N·m, dt s. "n" is the number of movable joints.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from .dataset import Dataset
from .urdf import write_urdf


@contextlib.contextmanager
def _quiet_c_output():
    """Drop what C code prints to fds 1 and 2 meanwhile (pybullet's build time and 'argv[0]=')."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
        yield
    finally:
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None).fflush(None)  # C stdio may still hold the text in its buffer
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)


class _PyBulletOnFirstUse:
    """Stands for the ``pybullet`` module until it is needed: importing it prints its build time
    from C, so it is imported (quietly) by the first :class:`Session`, not by ``import studylib.sim``."""

    def __getattr__(self, name):
        return getattr(_load_pybullet(), name)


p = _PyBulletOnFirstUse()  # replaced by the pybullet module itself on first use
BulletClient = None        # pybullet_utils.bullet_client.BulletClient, set on first use
_MOVABLE = None            # (p.JOINT_REVOLUTE, p.JOINT_PRISMATIC), set on first use


def _load_pybullet():
    """Import pybullet with its C prints dropped (once) and bind ``p``, ``BulletClient``, ``_MOVABLE``."""
    global p, BulletClient, _MOVABLE
    if BulletClient is None:
        with _quiet_c_output():
            import pybullet
            from pybullet_utils.bullet_client import BulletClient as client_class
        p, BulletClient = pybullet, client_class
        _MOVABLE = (pybullet.JOINT_REVOLUTE, pybullet.JOINT_PRISMATIC)
    return p


def _floats(x, n: int | None = None) -> list[float]:
    """A flat Python list of floats (optionally broadcast from a scalar to length ``n``)."""
    arr = np.asarray(x, dtype=float).reshape(-1)
    if n is not None and arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if n is not None and arr.size != n:
        raise ValueError(f"expected {n} values, got {arr.size}")
    return arr.tolist()


class Session:
    """One PyBullet physics client (DIRECT, no display), usable as a context manager.

    dt: fixed time step, s.  gravity: (3,) m/s² in the world frame.  Several sessions coexist.
    """

    def __init__(self, dt: float = 1e-3, gravity=(0.0, 0.0, -9.81), solver_iterations: int = 50):
        self.dt = float(dt)
        _load_pybullet()
        with _quiet_c_output():  # a BulletClient prints "argv[0]=" from C when it connects
            self.client = BulletClient(connection_mode=p.DIRECT)
        self.client.setTimeStep(self.dt)
        self.client.setGravity(*_floats(gravity, 3))
        self.client.setPhysicsEngineParameter(numSolverIterations=int(solver_iterations),
                                              solverResidualThreshold=0.0)
        self.steps = 0
        self._tmp = Path(tempfile.mkdtemp(prefix="studylib_sim_"))
        self._step = self.client.stepSimulation  # bound once: the wrapper's lookup is not free

    # -- lifetime --------------------------------------------------------------------------------
    def __enter__(self) -> "Session":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Disconnect and delete the temp URDF folder (safe to call twice)."""
        if getattr(self.client, "_client", -1) >= 0:
            self.client.disconnect()
        shutil.rmtree(self._tmp, ignore_errors=True)

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    # -- world -----------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time, s (steps × dt)."""
        return self.steps * self.dt

    def set_gravity(self, gravity) -> None:
        """Gravity vector (3,) m/s² in the world frame."""
        self.client.setGravity(*_floats(gravity, 3))

    def step(self) -> None:
        """Advance one time step dt."""
        self._step()
        self.steps += 1

    def load(self, urdf, base_position=(0.0, 0.0, 0.0), base_orientation_rpy=(0.0, 0.0, 0.0),
             fixed_base: bool = True, max_joint_velocity: float = 1000.0) -> "Body":
        """Load URDF text (a string starting with '<') or a path; returns a :class:`Body`.

        Always URDF_USE_INERTIA_FROM_FILE; zero linear/angular damping on every link and the base;
        default velocity motors off; joint speed clamp raised to ``max_joint_velocity`` rad/s.
        """
        text = str(urdf)
        path = write_urdf(text, self._tmp) if text.lstrip().startswith("<") else Path(text)
        c = self.client
        body_id = c.loadURDF(str(path), basePosition=_floats(base_position, 3),
                             baseOrientation=c.getQuaternionFromEuler(_floats(base_orientation_rpy, 3)),
                             useFixedBase=bool(fixed_base), flags=p.URDF_USE_INERTIA_FROM_FILE)
        for link in range(-1, c.getNumJoints(body_id)):
            c.changeDynamics(body_id, link, linearDamping=0.0, angularDamping=0.0)
            if link >= 0:
                c.changeDynamics(body_id, link, maxJointVelocity=float(max_joint_velocity))
        body = Body(self, body_id, fixed_base=bool(fixed_base))
        body.motors_off()
        return body

    def snapshot(self, body_or_target=None, width: int = 480, height: int = 360, distance: float = 1.0,
                 yaw: float = 45.0, pitch: float = -25.0, target=None, fov: float = 50.0) -> np.ndarray:
        """Render an RGB image (height, width, 3) uint8 with the tiny (software) renderer.

        The camera looks at ``target`` (3,) m, else at ``body_or_target`` (a Body: its base
        position; or a point), from ``distance`` m at ``yaw``/``pitch`` degrees.
        """
        if target is None:
            if isinstance(body_or_target, Body):
                target = self.client.getBasePositionAndOrientation(body_or_target.id)[0]
            else:
                target = (0.0, 0.0, 0.0) if body_or_target is None else body_or_target
        c = self.client
        view = c.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=_floats(target, 3),
                                                   distance=float(distance), yaw=float(yaw),
                                                   pitch=float(pitch), roll=0.0, upAxisIndex=2)
        proj = c.computeProjectionMatrixFOV(fov=float(fov), aspect=width / height,
                                            nearVal=0.01, farVal=20.0)
        img = c.getCameraImage(int(width), int(height), viewMatrix=view, projectionMatrix=proj,
                               renderer=p.ER_TINY_RENDERER)
        rgba = np.asarray(img[2], dtype=np.uint8).reshape(int(height), int(width), 4)
        return np.ascontiguousarray(rgba[..., :3])


class Body:
    """A loaded multibody: its movable joints, state, control and rigid-body dynamics.

    Attributes: ``id``; ``joints`` (n,) PyBullet joint indices of the movable joints (which are
    also their child link indices); ``names``; ``lower``/``upper`` (n,) rad limits (lower > upper
    means unlimited); ``axes_local`` (n, 3) joint axes in the child's URDF link frame.
    """

    def __init__(self, session: Session, body_id: int, fixed_base: bool = True):
        self.session = session
        self.fixed_base = fixed_base
        self.client = c = session.client
        self.id = body_id
        infos = [c.getJointInfo(body_id, j) for j in range(c.getNumJoints(body_id))]
        movable = [info for info in infos if info[2] in _MOVABLE]
        self.joints = [info[0] for info in movable]
        self.names = [info[1].decode() for info in movable]
        self.lower = np.array([info[8] for info in movable])
        self.upper = np.array([info[9] for info in movable])
        self.axes_local = np.array([self._axis_in_link_frame(info) for info in movable]).reshape(-1, 3)
        self.parents = [info[16] for info in movable]
        self.n = len(self.joints)
        self.n_links = len(infos)

    def _axis_in_link_frame(self, info) -> np.ndarray:
        """Joint axis (3,) in the child's URDF link frame. getJointInfo gives it in the child's
        inertial (principal-axes) frame, which is rotated when the inertia has products."""
        orn = self.client.getDynamicsInfo(self.id, info[0])[4]
        rot = np.array(self.client.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return rot @ np.asarray(info[13], dtype=float)

    # -- state -----------------------------------------------------------------------------------
    def set_state(self, q, qd=None) -> None:
        """Reset joint positions q (n,) rad and velocities qd (n,) rad/s (default 0)."""
        q = _floats(q, self.n)
        qd = [0.0] * self.n if qd is None else _floats(qd, self.n)
        for j, qj, qdj in zip(self.joints, q, qd):
            self.client.resetJointState(self.id, j, qj, qdj)

    def state_tuple(self) -> tuple[tuple, tuple, tuple]:
        """(q, qd, applied_tau) as tuples of floats: the fast form for per-step loops."""
        states = self.client.getJointStates(self.id, self.joints)
        return (tuple(s[0] for s in states), tuple(s[1] for s in states), tuple(s[3] for s in states))

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, applied_tau) as (n,) arrays.

        applied_tau is the motor (constraint) torque PyBullet applied on the last step under
        POSITION/VELOCITY_CONTROL; under TORQUE_CONTROL PyBullet reports 0 here (measured).
        """
        return tuple(np.array(v) for v in self.state_tuple())

    # -- control ---------------------------------------------------------------------------------
    def motors_off(self) -> None:
        """Disable the default velocity motors (VELOCITY_CONTROL with zero force)."""
        self.client.setJointMotorControlArray(self.id, self.joints, p.VELOCITY_CONTROL,
                                              targetVelocities=[0.0] * self.n, forces=[0.0] * self.n)

    def torque_control(self, tau) -> None:
        """Apply motor torques tau (n,) N·m for the next step only (call every step)."""
        self.client.setJointMotorControlArray(self.id, self.joints, p.TORQUE_CONTROL,
                                              forces=_floats(tau, self.n))

    def position_control(self, q_target, max_force, max_velocity=None, kp=None, kd=None) -> None:
        """PyBullet's built-in position servo towards q_target (n,) rad; stays on until changed.

        max_force (n,) or scalar N·m; max_velocity rad/s caps the servo's target speed; kp/kd are
        PyBullet's positionGain/velocityGain. Set per joint (setJointMotorControl2) so that
        maxVelocity is honoured.
        """
        target = _floats(q_target, self.n)
        force = _floats(max_force, self.n)
        vmax = None if max_velocity is None else _floats(max_velocity, self.n)
        kps = None if kp is None else _floats(kp, self.n)
        kds = None if kd is None else _floats(kd, self.n)
        for i, j in enumerate(self.joints):
            kwargs = {"targetPosition": target[i], "targetVelocity": 0.0, "force": force[i]}
            if vmax is not None:
                kwargs["maxVelocity"] = vmax[i]
            if kps is not None:
                kwargs["positionGain"] = kps[i]
            if kds is not None:
                kwargs["velocityGain"] = kds[i]
            self.client.setJointMotorControl2(self.id, j, p.POSITION_CONTROL, **kwargs)

    def apply_joint_torques(self, tau, axes_world=None) -> None:
        """Apply tau (n,) N·m as pure joint torques for the next step only, without a motor.

        Each joint i gets an equal-and-opposite pair of external torques ±tau_i·a_i (WORLD_FRAME)
        on its child and parent links, a_i its world axis (n, 3) (computed if not given). Leaves
        the joint motors free for position control. Revolute joints only.
        """
        axes = self.joint_axes_world() if axes_world is None else np.asarray(axes_world, dtype=float)
        net = np.zeros((self.n_links + 1, 3))  # row 0 is the base (-1)
        for i, (j, parent) in enumerate(zip(self.joints, self.parents)):
            net[j + 1] += tau[i] * axes[i]
            net[parent + 1] -= tau[i] * axes[i]
        for link in range(-1 if not self.fixed_base else 0, self.n_links):
            if np.any(net[link + 1]):
                self.client.applyExternalTorque(self.id, link, net[link + 1].tolist(), p.WORLD_FRAME)

    # -- kinematics ------------------------------------------------------------------------------
    def link_frames(self) -> tuple[np.ndarray, np.ndarray]:
        """World positions (n_links, 3) m and rotation matrices (n_links, 3, 3) of the URDF link frames."""
        states = self.client.getLinkStates(self.id, list(range(self.n_links)), computeForwardKinematics=1)
        pos = np.array([s[4] for s in states])
        rot = np.array([self.client.getMatrixFromQuaternion(s[5]) for s in states]).reshape(-1, 3, 3)
        return pos, rot

    def joint_axes_world(self) -> np.ndarray:
        """Joint axes (n, 3) in the world frame at the current state."""
        _, rot = self.link_frames()
        return np.einsum("nij,nj->ni", rot[self.joints], self.axes_local)

    def link_coms(self) -> np.ndarray:
        """World positions (n_links, 3) m of the link centres of mass at the current state."""
        states = self.client.getLinkStates(self.id, list(range(self.n_links)), computeForwardKinematics=1)
        return np.array([s[0] for s in states])

    def link_masses(self) -> np.ndarray:
        """Masses (n_links,) kg of the links (base excluded)."""
        return np.array([self.client.getDynamicsInfo(self.id, link)[0] for link in range(self.n_links)])

    def link_inertia(self, link: int) -> np.ndarray:
        """Inertia tensor (3, 3) kg·m² about the COM of ``link``, in its URDF link frame, as loaded."""
        info = self.client.getDynamicsInfo(self.id, link)
        rot = np.array(self.client.getMatrixFromQuaternion(info[4])).reshape(3, 3)
        return rot @ np.diag(info[2]) @ rot.T

    # -- rigid-body dynamics (no friction, no motors) --------------------------------------------
    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """Joint torques (n,) N·m = M(q) qdd + C(q, qd) qd + g(q) for one state."""
        return np.array(self.client.calculateInverseDynamics(
            self.id, _floats(q, self.n), _floats(qd, self.n), _floats(qdd, self.n)))

    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space mass matrix M(q) (n, n) kg·m²."""
        return np.array(self.client.calculateMassMatrix(self.id, _floats(q, self.n)))

    def gravity(self, q) -> np.ndarray:
        """Gravity torques g(q) (n,) N·m = inverse_dynamics(q, 0, 0)."""
        zeros = [0.0] * self.n
        return np.array(self.client.calculateInverseDynamics(self.id, _floats(q, self.n), zeros, zeros))


class RigidModel:
    """A plant's rigid-body model answered by PyBullet: one URDF loaded, on first use, in a session
    of its own (no friction, no motors), the body every plant's ``inverse_dynamics``,
    ``mass_matrix`` and ``gravity`` delegate to.

    Each query takes one state, ``(n,)`` arrays (or sequences) giving ``(n,)`` / ``(n, n)``, or rows
    ``(N, n)`` giving ``(N, n)`` / ``(N, n, n)``; rows are answered one by one through
    :class:`Body`'s calls. ``setup(session, body)`` runs once after loading (a plant's extra
    bodies or checks in the same session). :meth:`close` releases the session; the next query
    reopens it.
    """

    def __init__(self, urdf: str, dt: float = 1e-3, setup=None):
        self.urdf = urdf
        self.dt = float(dt)
        self.setup = setup
        self.session: Session | None = None
        self._body: Body | None = None

    @property
    def body(self) -> "Body":
        """The loaded :class:`Body` (opening the session on first use)."""
        if self.session is None:
            self.session = Session(dt=self.dt)
            self._body = self.session.load(self.urdf)
            if self.setup is not None:
                self.setup(self.session, self._body)
        return self._body

    def close(self) -> None:
        if self.session is not None:
            self.session.close()
        self.session = self._body = None

    @staticmethod
    def _batched(fn, *arrays):
        rows = [np.atleast_2d(np.asarray(a, dtype=float)) for a in arrays]
        out = np.array([fn(*r) for r in zip(*rows)])
        return out[0] if np.ndim(arrays[0]) == 1 else out

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """M(q) qdd + C(q, qd) qd + g(q), no friction: (n,) or (N, n) N·m."""
        return self._batched(self.body.inverse_dynamics, q, qd, qdd)

    def mass_matrix(self, q) -> np.ndarray:
        """M(q): (n, n) or (N, n, n) kg·m²."""
        return self._batched(self.body.mass_matrix, q)

    def gravity(self, q) -> np.ndarray:
        """g(q): (n,) or (N, n) N·m (what the motors must supply to hold still)."""
        return self._batched(self.body.gravity, q)


class Recorder:
    """Collects per-step samples in Python lists; ``dataset()`` vectorises once at the end.

    ``add(t, q, qd, tau, qdd=None, **extras)`` takes scalars / tuples of floats (no numpy in
    the loop). Extras named at construction are required on every ``add``.
    """

    def __init__(self, extras=()):
        self.t, self.q, self.qd, self.tau, self.qdd = [], [], [], [], []
        self.extras = {name: [] for name in extras}

    def __len__(self) -> int:
        return len(self.t)

    def add(self, t, q, qd, tau, qdd=None, **extras) -> None:
        """Append one sample: t s; q, qd, tau (and qdd) sequences of n floats; extras by name."""
        self.t.append(t)
        self.q.append(q)
        self.qd.append(qd)
        self.tau.append(tau)
        self.qdd.append(qdd)
        for name, values in self.extras.items():
            values.append(extras[name])

    def dataset(self, meta=None) -> Dataset:
        """All samples as one :class:`Dataset` (qdd kept only if every sample has it)."""
        has_qdd = len(self.qdd) > 0 and all(v is not None for v in self.qdd)
        n = len(self.q[0]) if self.q else 0
        shape = (len(self.t), n)
        return Dataset(
            t=np.array(self.t, dtype=float),
            q=np.array(self.q, dtype=float).reshape(shape),
            qd=np.array(self.qd, dtype=float).reshape(shape),
            tau=np.array(self.tau, dtype=float).reshape(shape),
            qdd=np.array(self.qdd, dtype=float).reshape(shape) if has_qdd else None,
            extras={k: np.array(v) for k, v in self.extras.items()},
            meta=dict(meta or {}),
        )


# -- per-step joint torques from small laws of the state ------------------------------------------
# A plant's friction and motor laws are plain functions ``law(q, qd, u) -> n floats`` (N·m acting ON
# the joints; q, qd tuples of floats, u the step's command or None). They run every step in Python
# scalars: small numpy operations in a per-step loop cost ~5× in speed (shared/notes/pybullet.md).

def coulomb_viscous(b, fc, v_eps: float):
    """Smooth friction law per joint: tau_f = -b·qd - fc·tanh(qd / v_eps) (N·m·s/rad, N·m, rad/s)."""
    from math import tanh

    b, fc, ve = tuple(float(v) for v in b), tuple(float(v) for v in fc), float(v_eps)
    idx = tuple(range(len(b)))

    def law(q, qd, u=None):
        return tuple(-b[i] * qd[i] - fc[i] * tanh(qd[i] / ve) for i in idx)

    return law


def coulomb_motors(body: "Body", fc) -> None:
    """Exact (set-valued) Coulomb friction: a velocity motor per joint with target 0 and maximum
    force fc (n,) N·m, set once. It holds a joint whose load is below fc (stick) and opposes
    motion with fc otherwise (slip); static = kinetic. TORQUE_CONTROL each step leaves it in place;
    it needs the solver settings of :class:`Session` (50 iterations, zero residual threshold)."""
    body.client.setJointMotorControlArray(body.id, body.joints, p.VELOCITY_CONTROL,
                                          targetVelocities=[0.0] * body.n, forces=_floats(fc, body.n))


class TorqueLoop:
    """The per-step inner loop of a run: joint torques ``law(q, qd, u)`` applied every step.

    ``apply="motor"``: the torques go in as TORQUE_CONTROL (one step each; velocity motors set
    by :func:`coulomb_motors` stay active). ``apply="external"``: as equal-and-opposite external
    torque pairs ±tau_i·a_i on joint i's child and parent links, ``a_i = axes(q)[i]`` its world
    axis, which leaves the joint motors free for a position servo (revolute joints only; a fixed
    base receives nothing). ``step(q, qd, u)`` applies the torques for state (q, qd), advances one
    dt and returns the new ``(q, qd, tau_motor)`` tuples, tau_motor being what the joint motors
    (servo or friction motors) applied on that step. ``last`` holds the torques just applied.
    """

    def __init__(self, session: Session, body: "Body", law, apply: str = "motor", axes=None):
        if apply not in ("motor", "external"):
            raise ValueError(f"apply must be 'motor' or 'external', got {apply!r}")
        if apply == "external" and axes is None:
            raise ValueError("apply='external' needs axes(q) -> the world joint axes")
        c = session.client
        self._law, self._axes, self._external = law, axes, apply == "external"
        self._states, self._step = c.getJointStates, c.stepSimulation
        self._motor, self._torque_mode = c.setJointMotorControlArray, p.TORQUE_CONTROL
        self._apply_ext, self._world = c.applyExternalTorque, p.WORLD_FRAME
        self._id, self._joints = body.id, list(body.joints)
        self._idx = tuple(range(len(self._joints)))
        # external mode: per link, the (joint, sign) terms of its net torque, in joint order
        first = -1 if not body.fixed_base else 0
        terms = {link: [] for link in range(first, body.n_links)}
        for i, (j, parent) in enumerate(zip(body.joints, body.parents)):
            terms[j].append((i, True))
            if parent in terms:
                terms[parent].append((i, False))
        self._terms = tuple((link, tuple(t)) for link, t in terms.items())
        self.last = (0.0,) * len(self._joints)

    def read(self):
        """Current (q, qd, tau_motor) as tuples of floats."""
        st = self._states(self._id, self._joints)
        idx = self._idx
        return (tuple(st[i][0] for i in idx), tuple(st[i][1] for i in idx),
                tuple(st[i][3] for i in idx))

    def step(self, q, qd, u=None):
        """Apply the law's torques for (q, qd) and command u, step once, return the new state."""
        tau = self._law(q, qd, u)
        self.last = tau
        if self._external:
            axes, bid, w, apply = self._axes(q), self._id, self._world, self._apply_ext
            for link, terms in self._terms:
                x = y = z = 0.0
                for i, child in terms:
                    f, a = tau[i], axes[i]
                    if child:
                        x += f * a[0]
                        y += f * a[1]
                        z += f * a[2]
                    else:
                        x -= f * a[0]
                        y -= f * a[1]
                        z -= f * a[2]
                apply(bid, link, [x, y, z], w)
        else:
            self._motor(self._id, self._joints, self._torque_mode, forces=list(tau))
        self._step()
        return self.read()


# -- closed kinematic chains ------------------------------------------------------------------------
class LoopClosure:
    """A point-to-point loop closure on one body, and its dynamics in the independent coordinates.

    PyBullet simulates a closed chain as an open tree plus constraints, and its
    ``calculateMassMatrix``/``calculateInverseDynamics`` know only the tree. This class closes
    the loop (``createConstraint(..., JOINT_POINT2POINT, ...)``, pivots given in each link's URDF
    frame and converted to the centre-of-mass frame PyBullet expects) and projects the tree's
    dynamics onto the independent coordinates q_a (e.g. the actuated joints):

    * loop equations g(q) = p_a(q) − p_b(q) = 0 (the rows in ``rows``), Jacobian G = ∂g/∂q;
      with q = (q_a, q_d) split by ``independent``, q̇_d = −G_d⁻¹ G_a q̇_a, i.e. q̇ = S(q) q̇_a;
    * q̈ = S q̈_a + Ṡq̇_a with Ṡq̇_a = (0, −G_d⁻¹ Ġq̇) (Ġq̇ by a central difference of G along q̇);
    * M_a = Sᵀ M S and F_a = Sᵀ (M (S q̈_a + Ṡ q̇_a) + h) = Sᵀ ID_tree(q, q̇, S q̈_a + Ṡ q̇_a):
      the generalised forces on q_a (the actuator torques when the dependent joints are
      unactuated and free), since the constraint forces Gᵀλ do no work along S (SᵀGᵀ = 0).

    Joint indices here count the body's movable joints in order (``body.joints``), n of them.

    Parameters
    ----------
    body : Body
        The loaded tree (fixed base).
    link_a, link_b : int
        PyBullet link indices of the two links the loop joins.
    point_a, point_b : (3,) m
        The joining point in each link's URDF frame.
    independent : sequence of int
        Indices (0..n-1) of the independent coordinates; the rest are dependent and must be as
        many as ``rows``.
    rows : sequence of int, default (0, 1, 2)
        Which world components of p_a − p_b are independent equations (a planar loop: (0, 1)).
    max_force : float, default 1e6
        The constraint's force limit, N (large: the loop must not give way).
    """

    def __init__(self, body: "Body", link_a: int, point_a, link_b: int, point_b, independent,
                 rows=(0, 1, 2), max_force: float = 1e6):
        self.body = body
        c = body.client
        self.links = (int(link_a), int(link_b))
        self.points_urdf = (_floats(point_a, 3), _floats(point_b, 3))
        self.rows = tuple(int(r) for r in rows)
        n = body.n
        self.independent = tuple(int(i) for i in independent)
        self.dependent = tuple(i for i in range(n) if i not in self.independent)
        if len(set(self.independent)) != len(self.independent) or not all(0 <= i < n for i in self.independent):
            raise ValueError(f"independent must be distinct indices in 0..{n - 1}, got {independent!r}")
        if len(self.dependent) != len(self.rows):
            raise ValueError(f"{len(self.dependent)} dependent coordinates need as many loop equations, "
                             f"got rows={self.rows}")
        self.pivots = tuple(self._com_pivot(link, pt) for link, pt in zip(self.links, self.points_urdf))
        self.id = c.createConstraint(body.id, self.links[0], body.id, self.links[1], p.JOINT_POINT2POINT,
                                     [0.0, 0.0, 1.0], self.pivots[0], self.pivots[1])
        self.max_force = float(max_force)
        c.changeConstraint(self.id, maxForce=self.max_force)

    def _com_pivot(self, link: int, point) -> list[float]:
        """A point in the link's URDF frame, in the link's centre-of-mass (inertial) frame."""
        info = self.body.client.getDynamicsInfo(self.body.id, link)
        rot = np.array(self.body.client.getMatrixFromQuaternion(info[4])).reshape(3, 3)
        return (rot.T @ (np.asarray(point, dtype=float) - np.asarray(info[3]))).tolist()

    def move_point_b(self, point_b) -> None:
        """Move the joining point on link b to ``point_b`` (3,) m in its URDF frame (a joint whose
        centre moves with the state, e.g. a flexure's pivot shift). The constraint corrects the
        resulting position error over the next steps; move it in small steps."""
        self.points_urdf = (self.points_urdf[0], _floats(point_b, 3))
        self.pivots = (self.pivots[0], self._com_pivot(self.links[1], point_b))
        self.body.client.changeConstraint(self.id, jointChildPivot=self.pivots[1], maxForce=self.max_force)

    # -- geometry at the current state -----------------------------------------------------------
    def points_world(self) -> np.ndarray:
        """World positions (2, 3) m of the joining point on link a and on link b, now."""
        c, out = self.body.client, []
        for link, piv in zip(self.links, self.pivots):
            st = c.getLinkState(self.body.id, link, computeForwardKinematics=1)
            rot = np.array(c.getMatrixFromQuaternion(st[1])).reshape(3, 3)
            out.append(np.asarray(st[0]) + rot @ np.asarray(piv))
        return np.array(out)

    def error(self) -> float:
        """Loop closure error |p_a − p_b| m at the current state."""
        pa, pb = self.points_world()
        return float(np.linalg.norm(pa - pb))

    # -- kinematics at a given tree state (no reset) ----------------------------------------------
    def jacobian(self, q) -> np.ndarray:
        """G(q) = ∂(p_a − p_b)/∂q, (len(rows), n), at tree positions q (n,) rad."""
        # calculateJacobian's localPosition is measured from the link's URDF frame (pybullet
        # 3.2.7; its docs say "around its center of mass", which a finite-difference test refutes)
        c, n = self.body.client, self.body.n
        ql, zeros = _floats(q, n), [0.0] * n
        ja = c.calculateJacobian(self.body.id, self.links[0], self.points_urdf[0], ql, zeros, zeros)[0]
        jb = c.calculateJacobian(self.body.id, self.links[1], self.points_urdf[1], ql, zeros, zeros)[0]
        G = np.asarray(ja) - np.asarray(jb)
        return G[list(self.rows)]

    def velocity_map(self, q) -> np.ndarray:
        """S(q) (n, n_a): q̇ = S q̇_a on the loop."""
        G = self.jacobian(q)
        ia, idd = list(self.independent), list(self.dependent)
        S = np.zeros((self.body.n, len(ia)))
        S[ia, np.arange(len(ia))] = 1.0
        S[idd] = -np.linalg.solve(G[:, idd], G[:, ia])
        return S

    def bias_acceleration(self, q, qd, eps: float = 1e-6) -> np.ndarray:
        """Ṡ q̇_a (n,) rad/s²: the tree acceleration on the loop when q̈_a = 0, at (q, qd) on the loop.

        (0 on q_a, −G_d⁻¹ Ġq̇ on q_d); Ġq̇ by a central difference of G along q̇ (step eps·q̇/|q̇|).
        """
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        speed = float(np.linalg.norm(qd))
        out = np.zeros(self.body.n)
        if speed == 0.0:
            return out
        h = eps / speed
        Gdot_qd = (self.jacobian(q + h * qd) - self.jacobian(q - h * qd)) @ qd / (2 * h)
        idd = list(self.dependent)
        out[idd] = -np.linalg.solve(self.jacobian(q)[:, idd], Gdot_qd)
        return out

    def project(self, q, qd_a, qdd_a):
        """(M_a, F_a): the dynamics in the independent coordinates at tree positions q on the loop.

        qd_a, qdd_a: (n_a,) independent velocities and accelerations. M_a = SᵀMS (n_a, n_a);
        F_a = Sᵀ ID_tree(q, S q̇_a, S q̈_a + Ṡ q̇_a) (n_a,), the forces on q_a (tree springs,
        dampers or motors on the dependent joints not included: add Sᵀτ of them yourself).
        """
        q = np.asarray(q, dtype=float)
        S = self.velocity_map(q)
        qd = S @ np.asarray(qd_a, dtype=float)
        qdd = S @ np.asarray(qdd_a, dtype=float) + self.bias_acceleration(q, qd)
        M = self.body.mass_matrix(q)
        return S.T @ M @ S, S.T @ self.body.inverse_dynamics(q, qd, qdd)

    def solve(self, q_guess, tol: float = 1e-12, max_iter: int = 50) -> np.ndarray:
        """Tree positions (n,) on the loop with q_a = q_guess[independent], by Newton on the
        dependent ones from q_guess (uses and then restores the body's state)."""
        body = self.body
        saved = body.state_tuple()[:2]
        q = np.asarray(q_guess, dtype=float).copy()
        idd = list(self.dependent)
        try:
            for _ in range(max_iter):
                body.set_state(q)
                pa, pb = self.points_world()
                g = (pa - pb)[list(self.rows)]
                if np.max(np.abs(g)) < tol:
                    return q
                q[idd] -= np.linalg.solve(self.jacobian(q)[:, idd], g)
            raise ArithmeticError(f"loop closure did not converge from {q_guess} (residual {np.abs(g).max():.2e} m)")
        finally:
            body.set_state(saved[0], saved[1])
