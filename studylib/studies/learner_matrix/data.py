"""Study 06's data protocol: one kind of trajectory for every plant, recorded the same way.

For each plant of the matrix (its *rig*, :data:`RIGS`) a joint reference is drawn from paper 01's
smooth random functions (eq. 5, the non-periodic form its reference builds), one per joint,
scaled to ``amplitude`` of each joint's half range about the range's centre. The plant tracks it
under torque control with joint PD plus the plant's exact model as feedforward (a well-identified
data-collection controller, the same on every plant) and every ``record_dt`` s the state and the
commanded torque are logged: ``q``, ``qd``, ``qdd`` = (qd after the step − qd before)/dt, ``tau``.
So a sample (q, qd, qdd) → tau is exactly what the simulated plant did in one step, friction
included, and the learners see what a torque-controlled rig would log.

The trajectories of a plant, each its own random stream under the study's seed:

- ``train``: ``n_train`` runs of ``duration`` s at the training wavelengths (the pool that the
  sample sizes are drawn from);
- ``val``: one run (the validation set of every learner's stopping rule);
- ``test``: one run at a wavelength inside the training band (in distribution; also the
  reference of the closed-loop runs);
- ``ood``: one run at ``ood_wavelength``, shorter than any training one: the same joint range
  at higher speeds and accelerations, a speed range left out of training.

The under-actuated 2R arm of study 03 (a rig with a ``passive`` joint) joins with its actuated
joint's inverse dynamics. Its reference is a path for joint 1 alone (joint 2 starts stretched, at
0, and moves only as the coupling moves it), and its data-collection controller is joint 1's PD
without feedforward: the exact torque on joint 1 depends on the passive joint's acceleration,
which a reference of joint 1 does not fix. Its samples are the full (q, q̇, q̈) → τ with τ₂ = 0,
as the plant logs them (nothing acts on a passive joint, which a DeLaN learns as its second
equation); only τ₁ is scored. Its closed-loop reference is the motion its test run made
(:func:`loop_reference`), which the arm can follow exactly, so the exact model is a true floor.
Its band is the protocol's compressed in time (``Rig.time_scale``, its wavelengths × 1/4), the one
deviation from the common trajectories: the passive joint moves only where the torque that holds
link 2 locked, m21·q̈1 + h2, exceeds its bearing's Coulomb friction F2, i.e. above about
F2 / m21 = 2.1 rad/s² of q̈1 from rest, and the protocol's 4-8 s wavelengths stay under it (joint 2
never leaves 0), so its data would be those of a one-link arm with joint 2's state as round-off.
1/4 is the largest power-of-two compression at which every training wavelength frees joint 2 (at
1/2 the 8 s runs, then 4 s, stay held); the tests check both sides.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import control
from ...cache import Cache
from ...dataset import Dataset
from ...plants.arm2r import Arm2RParams, Arm2RPlant
from ...plants.arms import MICO_TABLE_RANGES, FetchParams, FetchPlant, MicoParams, MicoPlant, fetch_ranges
from ...plants.flexure import FlexureParams, FlexurePlant
from ...plants.wrist import WristParams, WristPlant
from ...seeds import child_stream
from ...trajectories import scale_to, smooth_random_nonperiodic

NAME = "06_learner_matrix"
KINDS = ("train", "val", "test", "ood")


# -- the rigs: what the protocol needs of each plant ----------------------------------------------
@dataclass(frozen=True)
class Rig:
    """One plant of the matrix: how to build it, its joint range, its control step and its loop.

    ``build()`` returns the plant. ``loop="torque"``: the plant offers ``torque_session()`` (a
    stepper of :mod:`studylib.control`, driven by joint PD at the protocol's bandwidth) and
    ``model_torque(q, qd, qdd)``, its exact inverse dynamics with friction (the exact-model
    reference). ``loop="flexure"``: the five-bar of study 01 runs its own loop, PD on its quantised
    encoders with study 01's gains (``dataset(q_ref, feedforward)``), forces F in N on its levers;
    its reference model is the white-box rigid model (``inverse_dynamics``: no force offsets, none
    of the plant's unmodelled effects). ``lower``/``upper``: the joint range (rad; m for a
    prismatic joint) that references are centred in; ``dt``: the plant's step (s). ``passive``: the
    joints with no motor (the 2R arm's joint 2): no PD gain, no feedforward, never scored, and the
    rig's data and closed loop as the module docstring says. ``time_scale``: the rig's wavelengths
    are the protocol's times this (1: the common band; the 2R arm's is compressed, as the module
    docstring says)."""

    name: str
    title: str
    n: int
    dt: float
    lower: tuple
    upper: tuple
    mass_factor: float = 1.0  # real / nominal mass, for the PD gains from the model's M(q)
    loop: str = "torque"
    passive: tuple = ()
    time_scale: float = 1.0

    @property
    def active(self) -> list[int]:
        """The actuated joints (the columns every score reads)."""
        return [j for j in range(self.n) if j not in self.passive]

    @property
    def centre(self) -> np.ndarray:
        return (np.asarray(self.lower) + np.asarray(self.upper)) / 2

    @property
    def half_range(self) -> np.ndarray:
        return (np.asarray(self.upper) - np.asarray(self.lower)) / 2

    def build(self):
        if self.name not in _PLANTS:
            raise ValueError(f"unknown plant {self.name!r}; accepted: {', '.join(_PLANTS)}")
        return _PLANTS[self.name]()

    def exact_torque(self, plant, q, qd, qdd) -> np.ndarray:
        """The reference model's torques (forces) for a motion: the plant's exact inverse dynamics
        (``model_torque``) where it has one, else its white-box model (the flexure)."""
        if self.loop == "flexure":
            return plant.inverse_dynamics(q, qd, qdd)
        return plant.model_torque(q, qd, qdd)

    def exact_mass_matrix(self, plant, q) -> np.ndarray:
        """The plant's true M(q) (the arms' model is nominal: times their mass factor)."""
        return self.mass_factor * plant.mass_matrix(q)


_PLANTS = {"wrist": WristPlant, "mico": MicoPlant, "fetch": FetchPlant, "flexure": FlexurePlant, "arm2r": Arm2RPlant}


def _rigs() -> dict[str, Rig]:
    # the ranges the studies draw their targets and waypoints from (04: the limits less the target
    # margin; 05: Table 1's MICO ranges and Table 2's Fetch ranges inside the hard stops)
    w = WristParams()
    wl = np.asarray(w.limits) - w.target_margin
    mico = MICO_TABLE_RANGES
    fetch = fetch_ranges(FetchParams().range_margin)
    # the five-bar: the arm angles (rad) of the corners of study 01's ±30 mm square are ±0.29 rad
    flex = (-0.29, 0.29)
    # the 2R arm: study 03's square-wave runs sweep joint 1 over -1.21..0.83 rad (training command)
    # and -0.81..0.83 rad (test command), measured with Arm2RPlant.dataset; ±1 rad is that span.
    # Joint 2 is passive: its range is the stretched start, 0, where study 03's runs start too.
    # Its band is the protocol's × 1/4: at the protocol's own the passive joint is held by its
    # bearing friction (F2 / m21 = 2.1 rad/s² of qdd1 to break away; see the module docstring)
    return {
        "wrist": Rig("wrist", "haptic wrist (study 04)", 3, w.dt, tuple(-wl), tuple(wl)),
        "mico": Rig("mico", "MICO arm (study 05)", 4, MicoParams().dt, *(tuple(v) for v in zip(*mico)),
                    mass_factor=MicoParams().mass_factor),
        "fetch": Rig("fetch", "Fetch arm (study 05)", 8, FetchParams().dt, *(tuple(v) for v in zip(*fetch)),
                     mass_factor=FetchParams().mass_factor),
        "flexure": Rig("flexure", "flexure five-bar (study 01)", 2, FlexureParams().dt, (flex[0],) * 2, (flex[1],) * 2,
                       loop="flexure"),
        "arm2r": Rig("arm2r", "under-actuated 2R arm (study 03)", 2, Arm2RParams().dt, (-1.0, 0.0), (1.0, 0.0),
                     passive=(1,), time_scale=0.25),
    }


RIGS = _rigs()


# -- references and runs --------------------------------------------------------------------------
@dataclass(frozen=True)
class RunSpec:
    """One recorded run: which plant, which part of the protocol, its wavelength and length."""

    plant: str
    kind: str          # one of KINDS
    index: int
    wavelength: float  # s
    duration: float    # s
    amplitude: float   # fraction of each joint's half range
    record_dt: float   # s between logged samples
    bandwidth: float   # rad/s of the data-collection PD
    seed: int


def run_specs(P) -> list[RunSpec]:
    """Every run of the protocol for every plant of ``P.plants``, in a fixed order (each plant's
    wavelengths the protocol's × its rig's ``time_scale``)."""
    out = []
    for plant in P.plants:
        lams = [P.train_wavelengths[i % len(P.train_wavelengths)] for i in range(P.n_train)]
        parts = [("train", i, lam, P.duration) for i, lam in enumerate(lams)]
        parts += [("val", 0, P.val_wavelength, P.test_duration), ("test", 0, P.test_wavelength, P.test_duration),
                  ("ood", 0, P.ood_wavelength, P.test_duration)]
        ts = RIGS[plant].time_scale
        out += [RunSpec(plant, kind, i, float(lam) * ts, float(d), P.amplitude, P.record_dt, P.data_bandwidth, P.seed)
                for kind, i, lam, d in parts]
    return out


def reference(spec: RunSpec, rig: Rig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q_ref, qd_ref, qdd_ref), each (N, n), on the plant's step ``rig.dt``: eq. 5's non-periodic
    smooth random functions, one a joint from the run's own stream, peak ``amplitude`` × the
    joint's half range about its centre; derivatives by central differences on that grid."""
    n_steps = int(round(spec.duration / rig.dt))
    t = np.arange(n_steps) * rig.dt
    rng = child_stream(spec.seed, "reference", spec.plant, spec.kind, spec.index)
    f = smooth_random_nonperiodic(t, spec.wavelength, length=spec.duration, n_channels=rig.n, rng=rng)
    q = rig.centre + scale_to(f, 1.0) * (spec.amplitude * rig.half_range)
    qd = np.gradient(q, rig.dt, axis=0)
    return q, qd, np.gradient(qd, rig.dt, axis=0)


def pd_gains(rig: Rig, plant, bandwidth: float) -> tuple[np.ndarray, np.ndarray]:
    """Joint PD gains placing each joint, seen as its diagonal inertia at the range's centre, at
    ``bandwidth`` rad/s, critically damped (:func:`studylib.control.pd_gains`); 0 on a passive joint."""
    M = rig.exact_mass_matrix(plant, rig.centre)
    kp, kd = control.pd_gains(np.diag(M), bandwidth)
    kp[list(rig.passive)] = kd[list(rig.passive)] = 0.0
    return kp, kd


def run_loop(rig: Rig, plant, q_ref, qd_ref, feedforward, bandwidth: float) -> dict:
    """Track a reference on the plant's own step: PD (+ ``feedforward``, (N, n) or None) and return
    the true ``q``, ``qd`` and the commanded ``tau`` at every step, and the tracking RMSE (rad, over
    the actuated joints). A torque plant runs :func:`studylib.control.track` at ``bandwidth`` (a
    passive joint's feedforward set to 0: nothing applies it); the flexure its own loop."""
    if rig.loop == "flexure":
        ds = plant.dataset(q_ref, feedforward=feedforward, progress=False)
        q = ds.extras["q_true"]
        return {"q": q, "qd": ds.qd, "tau": ds.tau, "rmse": float(np.sqrt(np.mean((q - q_ref) ** 2)))}
    kp, kd = pd_gains(rig, plant, bandwidth)
    if feedforward is not None and rig.passive:
        feedforward = np.array(feedforward, dtype=float)
        feedforward[:, list(rig.passive)] = 0.0
    with plant.torque_session() as stepper:
        tr = control.track(stepper, q_ref, qd_ref, kp, kd, feedforward=feedforward)
    rmse = float(np.sqrt(np.mean(tr.error[:, rig.active] ** 2)))
    return {"q": tr.q, "qd": tr.qd, "tau": tr.tau, "rmse": rmse}


def collection_run(spec: RunSpec, rig: Rig, plant) -> tuple[tuple, dict]:
    """The data-collection run of ``spec`` on the plant's step: ((q_ref, qd_ref, qdd_ref),
    :func:`run_loop`'s record), tracked with PD + the reference model's feedforward (PD alone on
    a rig with a passive joint, whose exact torque needs the passive joint's motion)."""
    q_ref, qd_ref, qdd_ref = reference(spec, rig)
    ff = None if rig.passive else rig.exact_torque(plant, q_ref, qd_ref, qdd_ref)
    return (q_ref, qd_ref, qdd_ref), run_loop(rig, plant, q_ref, qd_ref, ff, spec.bandwidth)


def loop_reference(spec: RunSpec, rig: Rig, plant) -> tuple[np.ndarray, np.ndarray]:
    """(q_ref, qd_ref) on the plant's step that a closed-loop run along ``spec`` tracks: its
    reference, or on a rig with a passive joint the motion its collection run made (a reference of
    joint 1 alone does not say what joint 2 does; that motion is one the arm can follow)."""
    if rig.passive:
        r = collection_run(spec, rig, plant)[1]
        return r["q"], r["qd"]
    q_ref, qd_ref, _ = reference(spec, rig)
    return q_ref, qd_ref


def record(spec: RunSpec) -> Dataset:
    """Simulate one run (:class:`RunSpec`, :func:`collection_run`) and log every ``record_dt`` s
    (q, qd, qdd from the step, the commanded tau; extras: the closed-loop reference at the logged
    samples, which on a rig with a passive joint is the logged motion itself)."""
    rig = RIGS[spec.plant]
    plant = rig.build()
    (q_ref, qd_ref, qdd_ref), r = collection_run(spec, rig, plant)
    every = max(1, int(round(spec.record_dt / rig.dt)))
    k = np.arange(0, len(q_ref) - 1, every)  # the step after each logged one gives its qdd
    qdd = (r["qd"][k + 1] - r["qd"][k]) / rig.dt
    if rig.passive:  # the motion made is the reference a closed loop can follow (loop_reference)
        ref = {"q_ref": r["q"][k], "qd_ref": r["qd"][k], "qdd_ref": qdd}
    else:
        ref = {"q_ref": q_ref[k], "qd_ref": qd_ref[k], "qdd_ref": qdd_ref[k]}
    return Dataset(t=k * rig.dt, q=r["q"][k], qd=r["qd"][k], tau=r["tau"][k], qdd=qdd,
                   extras=ref,
                   meta={"plant": spec.plant, "kind": spec.kind, "index": spec.index,
                         "wavelength": spec.wavelength, "tracking_rmse_rad": r["rmse"]})


def _key(spec: RunSpec) -> dict:
    return {k: getattr(spec, k) for k in spec.__dataclass_fields__}


def make_data(P, jobs: int | None = None) -> dict[str, dict[str, list[Dataset]]]:
    """{plant: {kind: [Dataset, ...]}} for every run of :func:`run_specs`, through the cached map
    (stored runs loaded, the missing ones simulated on the executor and stored as each finishes)."""
    specs = run_specs(P)
    done = Cache(P.data_dir or None).map(f"{NAME}/runs", [_key(s) for s in specs], record, specs, code=__name__,
                                         jobs=jobs, desc="runs" if P.progress else None,
                                         encode=Dataset.to_arrays, decode=Dataset.from_arrays)
    out: dict = {p: {k: [] for k in KINDS} for p in P.plants}
    for s, ds in zip(specs, done):
        out[s.plant][s.kind].append(ds)
    return out


def arrays(ds_list: list[Dataset]) -> tuple[np.ndarray, np.ndarray]:
    """(X, y) = ([q, qd, qdd], tau) stacked over runs."""
    X = np.vstack([np.hstack([d.q, d.qd, d.qdd]) for d in ds_list])
    return X, np.vstack([d.tau for d in ds_list])


def histories(X: np.ndarray, length: int) -> np.ndarray:
    """(N, length, d) windows of one run's samples X (N, d), each ending at its own sample (the
    sequence learner's input: the last ``length`` samples, the newest last). Before the run's
    first sample the window repeats it, so every sample has a window and nothing crosses runs."""
    X = np.asarray(X, dtype=float)
    if length < 1:
        raise ValueError(f"a history holds at least one sample, got length={length}")
    padded = np.vstack([np.repeat(X[:1], length - 1, axis=0), X])
    return np.stack([padded[k:k + len(X)] for k in range(length)], axis=1)


def history_arrays(ds_list: list[Dataset], length: int) -> np.ndarray:
    """:func:`histories` of [q, qd, qdd] of every run, stacked over runs (rows as :func:`arrays`)."""
    return np.vstack([histories(np.hstack([d.q, d.qd, d.qdd]), length) for d in ds_list])


def subset_indices(n_pool: int, n: int, seed: int) -> np.ndarray:
    """``n`` sorted indices of a pool of ``n_pool`` training samples, drawn without replacement from
    the stream ``(seed, "subset", n)`` (the same subset for every learner of a plant)."""
    if n > n_pool:
        raise ValueError(f"asked for {n} training samples; the pool holds {n_pool}")
    return np.sort(child_stream(seed, "subset", n).permutation(n_pool)[:n])


def training_subset(X: np.ndarray, y: np.ndarray, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` samples of the training pool (:func:`subset_indices`)."""
    idx = subset_indices(len(X), n, seed)
    return X[idx], y[idx]
