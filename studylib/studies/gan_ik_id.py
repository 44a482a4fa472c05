"""Study 05: inverse kinematics and dynamics of a MICO and a Fetch arm learned by GANs.

Paper: "Learning inverse kinematics and dynamics of a robotic manipulator using generative
adversarial networks" (Robotics and Autonomous Systems, doi:10.1016/j.robot.2019.103386;
``shared/seeds/05_gan_inverse_kinematics_dynamics.txt``). Random joint-space waypoints, cubic segments tracked by a controller,
logged joint states, torques and end-effector positions (sections 4.1-4.2) train four GAN
variants (CGAN eq. 8, LSGAN eq. 9, BiGAN eqs. 10-11, DualGAN eqs. 12-13) and a fully connected
baseline, for the IK (end-effector position → joint angles) and the ID ((q, q̇, q̈) → τ), over
data sizes × generator deviations σ (Tables 4 and 5), against the analytical (CAD) model. Each
cell is trained with several seeds (the paper trained it once), and the claims, declared in
:data:`CLAIMS` through :mod:`studylib.claims`, are read seed by seed.

Everything the notebook computes lives here, so it is tested: the data sets, the task arrays,
the sweep (each cell an independent task through :mod:`studylib.parallel`, each finished cell
cached on disk so an interrupted sweep resumes), Tables 4/5, the figures and the scorecard.

Units: q rad (Fetch q[0] m), τ N·m (Fetch τ[0] N), end-effector positions m. RMSE is in these
original units, pooled over all output channels of a task (as the paper's tables).

Two decisions the paper leaves open:

* The last roll joint of each arm (MICO q4, Fetch q8) does not move the end-effector position:
  no function of the position can predict it, so the IK outputs are the other joints (MICO
  q1..q3, Fetch q1..q7; the Fetch's seven stay redundant for a 3-D position, as the paper's
  Fetch IK errors near 0.9 suggest).
* Segment speed: waypoints whose cubic segment would exceed a published joint speed limit are
  redrawn (``arms._DHArm.within_speed``).
"""

from __future__ import annotations

import fnmatch
import hashlib
import time
from dataclasses import asdict, dataclass

import numpy as np

from .. import claims as C
from .. import metrics, parallel
from ..cache import Cache, code_digest
from ..dataset import Dataset
from ..learners import MLPRegressor
from ..params import ParameterError, StudyParams, bounded
from ..plants import arms
from ..plants.arms import FetchParams, FetchPlant, MicoParams, MicoPlant, postprocess
from ..progress import tqdm
from ..trainer import TrainConfig
from . import Study

NAME = "05_gan_ik_id"
ROBOTS = ("mico", "fetch")
TASKS = ("ik", "id")
GANS = ("BiGAN", "DualGAN", "GAN", "LSGAN")   # the paper's column order (Tables 4, 5)
BASE = "Base"
DEV_STEP = 0.2                                # "Dev k" in the tables is σ = k × 0.2


@dataclass(frozen=True)
class Params(StudyParams):
    # data (sections 4.1-4.2)
    mico_trajectories: int = bounded(2, 1000)       # paper: 6 (the last one tests)
    mico_waypoints: int = bounded(2, 100_000)       # per trajectory, 8 s apart (paper: 100)
    mico_samples: int = bounded(10, 10_000_000)     # per trajectory after post-processing (paper: ~12,000)
    fetch_trajectories: int = bounded(2, 1000)      # paper: 2 (the last one tests)
    fetch_waypoints: int = bounded(2, 100_000)      # per trajectory, 4 s apart (paper: ~600)
    fetch_samples: int = bounded(10, 10_000_000)    # per trajectory after post-processing (paper: ~60,000)
    trim_s: float = bounded(0, 10_000)              # s dropped at each end of a trajectory
    window: int = bounded(1, 100_000)               # moving-average window, raw samples (paper: 50)
    # the sweep (Tables 4, 5)
    data_unit: int = bounded(10, 10_000_000)        # samples of "Da1" (paper: 10,000)
    sizes: tuple[int, ...] = bounded(1, 1000)       # data sizes in units, "Da#" (paper: 1..6)
    sigmas: tuple[float, ...] = bounded(0, 10)      # generator deviations σ, standardised units (paper: 0, .2, .4, .6)
    main_sigma: float = bounded(0, 10)              # the σ of every GAN cell outside sigma_sweep (one of sigmas)
    sigma_sweep: tuple[str, ...]                    # "robot/task/method" patterns (fnmatch) run at every σ of sigmas
    seeds: int = bounded(1, 1000)                   # seeds per cell: seed, seed + 1, ... (the paper: one run a cell)
    val_fraction: float = bounded(0, 1, lo_open=True, hi_open=True)  # paper: 0.2
    # networks (section 4.3, Table 3)
    hidden: int = bounded(1, 100_000)               # units per hidden layer (paper: 256)
    layers_ik: int = bounded(1, 100)                # hidden layers for the IK (paper: 3)
    layers_id: int = bounded(1, 100)                # hidden layers for the ID (paper: 5)
    negative_slope: float = bounded(0, 1, hi_open=True)  # LeakyReLU (paper: 0.1)
    epochs: int = bounded(1, 100_000)               # paper: 100
    batch_size: int = bounded(1, 1_000_000)         # not stated in the paper
    lr: float = bounded(0, 10, lo_open=True)        # Adam (not stated; Keras' default 1e-3)
    critic_steps: int = bounded(1, 100)             # DualGAN critic updates per generator update (not stated; WGAN-GP: 5)
    tune_evals: int = bounded(0, 100_000)           # Hyperopt TPE trials per task over Table 3's space; 0: its final choices

    def check(self):
        if not self.sizes or not self.sigmas:
            raise ParameterError(f"parameters 'sizes' {self.sizes} and 'sigmas' {self.sigmas} must not be empty")
        if self.main_sigma not in self.sigmas:
            raise ParameterError(f"parameter 'main_sigma' {self.main_sigma:g} must be one of 'sigmas' {self.sigmas}")
        combos = [f"{r}/{t}/{m}" for r in ROBOTS for t in TASKS for m in GANS]
        for pattern in self.sigma_sweep:
            if not fnmatch.filter(combos, pattern):
                raise ParameterError(f"parameter 'sigma_sweep': {pattern!r} matches no robot/task/method "
                                     f"(e.g. 'fetch/id/GAN', 'mico/*/*', '*')")
        if self.seed + self.seeds - 1 > 2**32 - 1:
            raise ParameterError("parameters 'seed' + 'seeds' - 1 must stay below 2**32")
        for robot in ROBOTS:
            n_traj, n = getattr(self, f"{robot}_trajectories"), getattr(self, f"{robot}_samples")
            pool = (n_traj - 1) * n
            if max(self.sizes) * self.data_unit > pool:
                raise ParameterError(
                    f"parameter 'sizes' asks up to {max(self.sizes)} × data_unit = {max(self.sizes) * self.data_unit} "
                    f"samples, more than the {robot} training pool ({n_traj - 1} trajectories × {n} samples = {pool})")
        if len(set(self.sizes)) != len(self.sizes) or len(set(self.sigmas)) != len(self.sigmas):
            raise ParameterError(f"parameters 'sizes' {self.sizes} and 'sigmas' {self.sigmas} must not repeat values")
        if int(self.data_unit * min(self.sizes) * (1 - self.val_fraction)) < 2:
            raise ParameterError("parameter 'data_unit' leaves fewer than 2 training samples at the smallest size")


PROFILES = {
    "ci": dict(mico_trajectories=2, mico_waypoints=6, mico_samples=240, fetch_trajectories=2, fetch_waypoints=4,
               fetch_samples=240, trim_s=2.0, data_unit=200, sizes=(1,), sigmas=(0.2,), main_sigma=0.2,
               sigma_sweep=("*",), seeds=2, hidden=16, layers_ik=2, layers_id=2, epochs=3, batch_size=64,
               critic_steps=1, progress=False),
    # the whole grid, every cell with 3 seeds (the paper trained each cell once; 3 seeds give each
    # verdict its interval)
    "paper": dict(mico_trajectories=6, mico_waypoints=100, mico_samples=12_000, fetch_trajectories=2,
                  fetch_waypoints=600, fetch_samples=60_000, data_unit=10_000, sizes=(1, 2, 3, 4, 5, 6),
                  sigmas=(0.0, 0.2, 0.4, 0.6), main_sigma=0.2, sigma_sweep=("*",), seeds=3, hidden=256,
                  layers_ik=3, layers_id=5, epochs=100, critic_steps=5, tune_evals=30),
}


# -- data (sections 4.1-4.2, Figs. 8 and 10) ------------------------------------------------------
PLANTS = {"mico": MicoPlant, "fetch": FetchPlant}
PARAMS = {"mico": MicoParams, "fetch": FetchParams}


def trajectory_seed(P: Params, robot: str, k: int) -> int:
    """The seed of trajectory ``k`` of ``robot`` (distinct per robot and trajectory)."""
    return int(P.seed) * 1000 + (0 if robot == "mico" else 500) + int(k)


def _trajectory_job(job: dict) -> Dataset:
    """One post-processed trajectory (a task of :func:`make_trajectories`), through the cache."""
    plant = PLANTS[job["robot"]]()
    try:
        def make():
            raw = plant.dataset(job["n_waypoints"], seed=job["seed"], progress=job["progress"])
            kept = int(np.sum((raw.t >= raw.t[0] + job["trim_s"]) & (raw.t <= raw.t[-1] - job["trim_s"])))
            if kept < job["n_samples"]:
                raise ValueError(f"{job['robot']}: {job['n_waypoints']} waypoints give {kept} samples after "
                                 f"trimming, fewer than the {job['n_samples']} asked; add waypoints")
            # the factor that keeps at least n_samples (the paper: "about" 12,000 / 60,000)
            return postprocess(raw, job["trim_s"], window=job["window"], factor=kept // job["n_samples"])
        key = {k: job[k] for k in ("robot", "n_waypoints", "seed", "trim_s", "window", "n_samples")}
        key["plant"] = asdict(plant.params)
        return Cache(job["data_dir"] or None).dataset(f"{NAME}/{job['robot']}", key, make, code=arms)
    finally:
        plant.close()


def make_trajectories(P: Params, robots=ROBOTS, mapper=parallel.map) -> dict[str, list[Dataset]]:
    """{robot: its ``{robot}_trajectories`` trajectories}, all simulated in one parallel round by
    ``mapper`` (``parallel.map``: each trajectory a task) and cached under
    ``data/05_gan_ik_id/<robot>``. The last trajectory of each robot is its test trajectory."""
    for robot in robots:
        if robot not in PLANTS:
            raise ValueError(f"unknown robot {robot!r}; accepted: {', '.join(PLANTS)}")
    jobs = [dict(robot=robot, n_waypoints=getattr(P, f"{robot}_waypoints"), seed=trajectory_seed(P, robot, k),
                 trim_s=P.trim_s, window=P.window, n_samples=getattr(P, f"{robot}_samples"),
                 data_dir=P.data_dir, progress=False)
            for robot in robots for k in range(getattr(P, f"{robot}_trajectories"))]
    jobs.sort(key=lambda j: j["robot"] != "fetch")  # the long Fetch trajectories first
    done = mapper(_trajectory_job, jobs, desc="trajectories")
    return {robot: [ds for j, ds in zip(jobs, done) if j["robot"] == robot] for robot in robots}


def task_arrays(ds: Dataset, task: str) -> tuple[np.ndarray, np.ndarray]:
    """(X, Y) of one task on one trajectory. IK: end-effector position (m) → joint positions but
    the last roll (which does not move the position); ID: (q, q̇, q̈) → τ."""
    if task == "ik":
        return ds.extras["ee"], ds.q[:, :-1]
    if task == "id":
        return np.hstack([ds.q, ds.qd, ds.qdd]), ds.tau
    raise ValueError(f"unknown task {task!r}; accepted: {', '.join(TASKS)}")


def pools(trajs: list[Dataset], task: str) -> dict[str, np.ndarray]:
    """The training pool (every trajectory but the last: MICO 5, Fetch 1) and the test trajectory."""
    if len(trajs) < 2:
        raise ValueError(f"need at least 2 trajectories (train and test), got {len(trajs)}")
    XY = [task_arrays(ds, task) for ds in trajs]
    return {"X_pool": np.vstack([x for x, _ in XY[:-1]]), "Y_pool": np.vstack([y for _, y in XY[:-1]]),
            "X_test": XY[-1][0], "Y_test": XY[-1][1]}


def size_split(n_pool: int, size: int, data_unit: int, val_fraction: float, seed: int
               ) -> tuple[np.ndarray, np.ndarray]:
    """Indices (train, validation) into the pool for data size ``size`` ("Da#", in units of
    ``data_unit`` samples): the first size × data_unit of one seeded permutation of the pool
    (so Da1 ⊂ Da2 ⊂ ...), of which ``val_fraction`` (paper: 20 %) validates."""
    n = int(size) * int(data_unit)
    if n > n_pool:
        raise ValueError(f"size {size} × {data_unit} = {n} samples, but the pool holds {n_pool}")
    idx = np.random.default_rng(seed).permutation(n_pool)[:n]
    n_val = int(round(val_fraction * n))
    return idx[n_val:], idx[:n_val]


def analytical_rmse(plant, ds: Dataset) -> dict:
    """The analytical model on a trajectory: RNE on the nominal (CAD) inertials, no friction,
    against the logged torque. {"rmse": pooled, "rmse_joint": per joint} in N·m (Fetch τ[0] N)."""
    tau = plant.rne(ds.q, ds.qd, ds.qdd)
    return {"rmse": float(metrics.rmse(ds.tau, tau)), "rmse_joint": metrics.rmse(ds.tau, tau, axis=0).tolist()}


# -- the learners (section 3, Table 3) ------------------------------------------------------------
def train_config(net: dict, seed: int) -> TrainConfig:
    """Adam for ``epochs`` epochs, no early stopping (the paper's 100 epochs), best-validation weights."""
    return TrainConfig(epochs=net["epochs"], batch_size=net["batch_size"], lr=net["lr"], patience=None,
                       seed=seed, progress=False)


def _base(arch: dict, net: dict, sigma, seed: int):
    """The paper's baseline: a fully connected network, standardised inputs and outputs."""
    return MLPRegressor(hidden=(arch["hidden"],) * arch["layers"], activation=arch["activation"],
                        negative_slope=arch["negative_slope"], scale_y=True, config=train_config(net, seed),
                        seed=seed)


def _gan(kind: str):
    def make(arch: dict, net: dict, sigma, seed: int):
        from ..learners.gan import GANRegressor

        return GANRegressor(kind, hidden_layers=arch["layers"], hidden=arch["hidden"],
                            activation=arch["activation"], negative_slope=arch["negative_slope"],
                            sigma=float(sigma), d_steps=net["critic_steps"] if kind == "dualgan" else None,
                            config=train_config(net, seed), seed=seed)
    return make


# The methods of Tables 4 and 5: name -> make(arch, net, sigma, seed) -> an unfitted learner, where
# arch = {layers, hidden, activation, negative_slope} of the cell's task and net = net_config(...).
METHODS = {"BiGAN": _gan("bigan"), "DualGAN": _gan("dualgan"), "GAN": _gan("cgan"), "LSGAN": _gan("lsgan"),
           "Base": _base}


# -- the sweep (Tables 4 and 5) ---------------------------------------------------------------------
def net_config(P: Params, tuned: dict | None = None) -> dict:
    """Training settings and, per task, the architecture: Table 3's final choices from ``P``
    (layers_ik / layers_id × hidden, LeakyReLU(negative_slope)) unless ``tuned`` ({task: arch},
    from :func:`tune`) gives one."""
    net = dict(epochs=P.epochs, batch_size=P.batch_size, lr=P.lr, critic_steps=P.critic_steps)
    for task in TASKS:
        net[task] = dict((tuned or {}).get(task) or dict(
            layers=P.layers_ik if task == "ik" else P.layers_id, hidden=P.hidden, activation="leaky_relu",
            negative_slope=P.negative_slope))
    return net


def sweep_seeds(P: Params) -> tuple[int, ...]:
    """The seeds every cell is trained with: ``seed``, ``seed + 1``, ... (``seeds`` of them). A
    cell's seed draws its data size's split of the pool and initialises its networks."""
    return tuple(int(P.seed) + k for k in range(int(P.seeds)))


def cell_sigmas(P: Params, robot: str, task: str, method: str) -> tuple:
    """The σ a method runs at: the whole ``sigmas`` grid where ``sigma_sweep`` names the
    robot/task/method, else ``main_sigma`` alone; the baseline has none (None)."""
    if method == BASE:
        return (None,)
    if any(fnmatch.fnmatchcase(f"{robot}/{task}/{method}", pat) for pat in P.sigma_sweep):
        return tuple(float(s) for s in P.sigmas)
    return (float(P.main_sigma),)


def grid(P: Params, robots=ROBOTS, tasks=TASKS, methods=None) -> list[dict]:
    """Every cell of the sweep: robot × task × method × size × σ (:func:`cell_sigmas`; the
    baseline once per size, σ None) × seed (:func:`sweep_seeds`). Larger sizes first, so the
    long cells start early."""
    methods = tuple(METHODS) if methods is None else tuple(methods)
    cells = []
    for size in sorted(P.sizes, reverse=True):
        for robot in robots:
            for task in tasks:
                for m in methods:
                    for sigma in cell_sigmas(P, robot, task, m):
                        for seed in sweep_seeds(P):
                            cells.append(dict(robot=robot, task=task, method=m, size=int(size),
                                              sigma=None if sigma is None else float(sigma), seed=seed))
    return cells


def data_digest(pool: dict) -> str:
    """SHA-256 of a task's arrays (the cell cache follows the data, whatever produced them)."""
    h = hashlib.sha256()
    for k in sorted(pool):
        a = np.ascontiguousarray(pool[k], dtype=float)
        h.update(k.encode() + str(a.shape).encode() + a.tobytes())
    return h.hexdigest()


_POOLS: dict = {}  # a worker's loaded pools, by file


def cell_arrays(item: dict) -> dict:
    """The arrays of one sweep item: X/Y _train, _val (its size's split of the pool) and _test.
    The pool is read from the file the item names (once per process)."""
    path = item["pool"]
    if path not in _POOLS:
        with np.load(path, allow_pickle=False) as f:
            _POOLS.clear()  # one pool at a time keeps a worker's memory bounded
            _POOLS[path] = {k: f[k] for k in f.files}
    pool = _POOLS[path]
    sp = item["split"]
    tr, va = size_split(len(pool["X_pool"]), item["cell"]["size"], **sp)
    return {"X_train": pool["X_pool"][tr], "Y_train": pool["Y_pool"][tr], "X_val": pool["X_pool"][va],
            "Y_val": pool["Y_pool"][va], "X_test": pool["X_test"], "Y_test": pool["Y_test"]}


def run_cell(item: dict) -> dict:
    """Train one cell's method on its data size and score it (a task of :func:`run_sweep`).

    ``item``: cell (robot, task, method, size, sigma), net (:func:`net_config`), seed, pool (the
    task's arrays, a file) and split (:func:`size_split`'s arguments). Returns val_rmse, test_rmse
    (pooled over channels, original units), test_rmse_joint, and the wall-clock train_s and
    infer_ms (one prediction of one sample, the median of 50 calls)."""
    cell, net = item["cell"], item["net"]
    a = cell_arrays(item)
    model = METHODS[cell["method"]](net[cell["task"]], net, cell["sigma"], int(item["seed"]))
    t0 = time.perf_counter()
    model.fit(a["X_train"], a["Y_train"], a["X_val"], a["Y_val"])
    train_s = time.perf_counter() - t0
    val, test = model.predict(a["X_val"]), model.predict(a["X_test"])
    one, times = a["X_test"][:1], []
    for _ in range(50):
        t0 = time.perf_counter()
        model.predict(one)
        times.append(time.perf_counter() - t0)
    return {"val_rmse": float(metrics.rmse(a["Y_val"], val)), "test_rmse": float(metrics.rmse(a["Y_test"], test)),
            "test_rmse_joint": metrics.rmse(a["Y_test"], test, axis=0).tolist(),
            "train_s": train_s, "infer_ms": 1e3 * float(np.median(times))}


CELL_CODE = ("studylib.learners.mlp", "studylib.learners.gan", "studylib.trainer", "studylib.metrics")


def cell_code_digest() -> str:
    """SHA-256 of the code that computes a cell: the learners, the trainer and the metrics (and
    every studylib module they import), and the source of this module's functions a cell runs.
    Editing the plots or the claims here keeps the stored cells; editing a learner reruns them."""
    import inspect

    h = hashlib.sha256(code_digest(CELL_CODE).encode())
    for fn in (size_split, train_config, _base, _gan, cell_arrays, run_cell):
        h.update(inspect.getsource(fn).encode())
    h.update(repr(sorted((m, f.__qualname__, f.__closure__[0].cell_contents if f.__closure__ else None)
                         for m, f in METHODS.items())).encode())
    return h.hexdigest()


def _cell_key(cell: dict, net: dict, split: dict, digest: str, fn) -> dict:
    """The cache key of a cell. Its seed enters through ``split`` (whose seed draws the split and
    initialises the networks), so a cell of the first seed keeps the key it had when every cell
    was trained once with ``P.seed``."""
    net = {**{k: v for k, v in net.items() if k not in TASKS}, "arch": net[cell["task"]]}  # its own task's
    cell = {k: v for k, v in cell.items() if k != "seed"}
    return {"cell": cell, "net": net, "split": split, "data": digest,
            "fn": f"{getattr(fn, '__module__', '')}.{getattr(fn, '__qualname__', repr(fn))}"}


def run_sweep(cells: list[dict], data: dict, P: Params, cell_fn=run_cell, jobs: int | None = None,
              scheduler: str | None = None, cache: Cache | None = None, net: dict | None = None) -> list[dict]:
    """Run every cell (results in input order) through the shared executor; each result is
    stored as it finishes, so a rerun (after an interruption, or with the same parameters)
    computes only the cells not yet on disk.

    data: {(robot, task): :func:`pools` arrays}, written once to the cache (the items name the
    file: workers need the same file system, as for any studylib cluster). ``jobs``/``scheduler``:
    as :func:`parallel.executor` (default ``STUDYLIB_SCHEDULER``, else a local cluster of
    ``STUDYLIB_JOBS`` or all cores; 1 = in-process). A cell's key is its parameters, the
    networks', the split and its seed (the cell's ``seed``, else ``P.seed``), the digest of its
    data and ``cell_fn``'s name, and :func:`cell_code_digest`."""
    cache = cache or Cache(P.data_dir or None)
    ns, code = f"{NAME}/cells", cell_code_digest()
    net = net or net_config(P)
    splits = [{"data_unit": P.data_unit, "val_fraction": P.val_fraction, "seed": int(c.get("seed", P.seed))}
              for c in cells]  # a cell without a seed (the Table 3 search) takes P.seed
    files, digests = {}, {}
    for k, pool in data.items():
        digests[k] = data_digest(pool)
        cache.get_or_make(f"{NAME}/pools", {"data": digests[k]}, lambda pool=pool: pool)
        files[k] = str(cache.paths(f"{NAME}/pools", {"data": digests[k]})[0])
    keys = [dict(_cell_key(c, net, sp, digests[(c["robot"], c["task"])], cell_fn), code=code)
            for c, sp in zip(cells, splits)]
    results: list = [None] * len(cells)
    todo = []
    for i, key in enumerate(keys):
        hit = cache.load(ns, key)
        if hit is None:
            todo.append(i)
        else:
            results[i] = _from_arrays(hit)
    if todo:
        items = [{"cell": cells[i], "net": net, "seed": splits[i]["seed"], "split": splits[i],
                  "pool": files[(cells[i]["robot"], cells[i]["task"])]} for i in todo]

        def done(j, result):
            results[todo[j]] = result
            cache.save(ns, keys[todo[j]], _to_arrays(result))

        with parallel.executor(jobs, scheduler) as ex:
            ex.map(cell_fn, items, desc=f"sweep: {len(todo)} of {len(cells)} cells" if P.progress else None,
                   limit=2 * ex.jobs, on_done=done)
    return results


# -- Table 3: the hyper-parameter search (paper section 3.4) ----------------------------------------
TABLE3 = {"layers": (3, 4, 5, 6, 7, 8), "hidden": (128, 256, 512, 1024),
          "activation": ("relu", "sigmoid", "leaky_relu"), "negative_slope": (0.1, 0.3, 0.4, 0.5, 0.7, 0.9)}


def tune(P: Params, data: dict, evals: int | None = None, space: dict | None = None, methods=None,
         jobs: int | None = None, scheduler: str | None = None) -> tuple[dict, dict]:
    """Hyperopt's TPE over Table 3's choices (``space``), one search per task, as section 3.4:
    "the cumulative performance of all proposed methods", the same choice for every method.

    A trial trains every method (``methods``, default all) on every robot of ``data`` at the
    largest data size and the middle σ of the grid, each training a sweep cell (run and stored by
    :func:`run_sweep`, so a rerun resumes); its loss is the sum of the validation RMSEs, each
    divided by the standard deviation of that robot's outputs (robots and units comparable).
    Returns ({task: arch}, {task: [(arch, loss), ...] in trial order}).
    """
    import hyperopt
    from hyperopt import hp

    space = space or TABLE3
    evals = P.tune_evals if evals is None else int(evals)
    if evals < 1:
        raise ValueError(f"tune needs at least one evaluation, got {evals}")
    methods = tuple(METHODS) if methods is None else tuple(methods)
    size, sigma = max(P.sizes), sorted(P.sigmas)[(len(P.sigmas) - 1) // 2]
    best, trials_out = {}, {}
    for task in TASKS:
        robots = [r for r in ROBOTS if (r, task) in data]
        if not robots:
            continue
        scale = {r: float(np.std(data[(r, task)]["Y_pool"])) for r in robots}
        cells = [dict(robot=r, task=task, method=m, size=int(size), sigma=None if m == BASE else float(sigma))
                 for r in robots for m in methods]
        log = []

        def objective(arch, task=task, cells=cells, log=log, scale=scale):
            arch = {"layers": int(arch["layers"]), "hidden": int(arch["hidden"]),
                    "activation": str(arch["activation"]), "negative_slope": float(arch["negative_slope"])}
            net = net_config(P, {task: arch})
            res = run_sweep(cells, {k: v for k, v in data.items() if k[1] == task}, P, jobs=jobs,
                            scheduler=scheduler, net=net)
            loss = float(sum(r["val_rmse"] / scale[c["robot"]] for c, r in zip(cells, res)))
            log.append((arch, loss))
            return loss

        hs = {k: hp.choice(k, list(v)) for k, v in space.items()}
        trials = hyperopt.Trials()
        hyperopt.fmin(objective, hs, algo=hyperopt.tpe.suggest, max_evals=evals, trials=trials,
                      rstate=np.random.default_rng(P.seed), show_progressbar=False)
        best[task] = min(log, key=lambda al: al[1])[0]
        trials_out[task] = log
    return best, trials_out


def _to_arrays(result: dict) -> dict:
    return {k: np.asarray(v, dtype=float) for k, v in result.items()}


def _from_arrays(arrays: dict) -> dict:
    return {k: (v.tolist() if v.ndim else float(v)) for k, v in arrays.items()}


def sweep_table(cells: list[dict], results: list[dict]) -> dict:
    """Our Tables 4/5 in the shape of :func:`paper_results`, one value per seed:
    {robot: {task: {method: {(size, sigma): (val_rmse, test_rmse)}}}} (Base at sigma None), each
    RMSE an array over the seeds in ascending order; every entry must have the same seeds."""
    by: dict = {}
    for c, r in zip(cells, results):
        key = (c["robot"], c["task"], c["method"], c["size"], c["sigma"])
        by.setdefault(key, {})[int(c.get("seed", 0))] = (r["val_rmse"], r["test_rmse"])
    seed_sets = {tuple(sorted(v)) for v in by.values()}
    if len(seed_sets) > 1:
        raise ValueError(f"the cells do not all have the same seeds: {sorted(seed_sets)}")
    out: dict = {}
    for (robot, task, m, size, sigma), runs in by.items():
        order = sorted(runs)
        out.setdefault(robot, {}).setdefault(task, {}).setdefault(m, {})[(size, sigma)] = (
            np.array([runs[k][0] for k in order]), np.array([runs[k][1] for k in order]))
    return out


def table_metrics(table: dict) -> dict:
    """The table as plain nested dicts for results.json: method → "Da{size}-s{σ}" →
    {"val": [one per seed], "test": [one per seed]}."""
    return {robot: {task: {m: {_label(k): {"val": _seed_list(v[0]), "test": _seed_list(v[1])}
                               for k, v in cells.items()} for m, cells in methods.items()}
                    for task, methods in tasks.items()} for robot, tasks in table.items()}


def _seed_list(v) -> list:
    return [float(x) for x in np.atleast_1d(v)]


def _label(key) -> str:
    size, sigma = key
    return f"Da{size}" + ("" if sigma is None else f"-s{sigma:g}")


# -- the paper's tables (typed from Tables 4 and 5) -----------------------------------------------
PAPER_TABLES = {  # Table 4 (MICO), Table 5 (Fetch): (Da, Dev) -> (BiGAN val, test, DualGAN val, test,
    # GAN val, test, LSGAN val, test[, Base val, test]); the Base columns are filled on one row per size
    "mico": {
        "ik": {
            (1, 0): (0.12, 0.4, 0.75, 0.73, 0.11, 0.4, 0.92, 1.04),
            (1, 1): (0.08, 0.48, 0.62, 0.7, 0.09, 0.39, 0.87, 1.0, 0.04, 0.54),
            (1, 2): (0.09, 0.44, 0.78, 0.76, 0.11, 0.46, 0.81, 0.98),
            (1, 3): (0.5, 0.53, 0.8, 0.8, 0.11, 0.41, 0.97, 1.02),
            (2, 0): (0.1, 0.34, 0.52, 0.64, 0.09, 0.31, 0.19, 0.38),
            (2, 1): (0.1, 0.46, 0.52, 0.66, 0.16, 0.36, 0.12, 0.37, 0.03, 0.36),
            (2, 2): (0.08, 0.37, 0.56, 0.65, 0.17, 0.38, 0.11, 0.55),
            (2, 3): (0.18, 0.38, 0.55, 0.68, 0.16, 0.38, 0.09, 0.37),
            (3, 0): (0.15, 0.28, 0.27, 0.5, 0.09, 0.26, 0.42, 0.8),
            (3, 1): (0.13, 0.32, 0.32, 0.51, 0.08, 0.29, 0.08, 0.33, 0.05, 0.29),
            (3, 2): (0.22, 0.38, 0.29, 0.5, 0.1, 0.3, 0.09, 0.54),
            (3, 3): (0.14, 0.33, 0.32, 0.48, 0.15, 0.34, 0.17, 0.75),
            (4, 0): (0.11, 0.22, 0.33, 0.47, 0.1, 0.25, 0.16, 0.29),
            (4, 1): (0.1, 0.23, 0.31, 0.43, 0.1, 0.27, 0.09, 0.23, 0.06, 0.26),
            (4, 2): (0.1, 0.24, 0.28, 0.4, 0.11, 0.24, 0.16, 0.68),
            (4, 3): (0.11, 0.26, 0.37, 0.54, 0.11, 0.26, 0.1, 0.27),
            (5, 0): (0.15, 0.22, 0.25, 0.36, 0.1, 0.2, 0.16, 0.23),
            (5, 1): (0.11, 0.22, 0.2, 0.33, 0.11, 0.23, 0.14, 0.24, 0.06, 0.22),
            (5, 2): (0.1, 0.23, 0.49, 0.6, 0.11, 0.24, 0.15, 0.26),
            (5, 3): (0.12, 0.25, 0.29, 0.43, 0.17, 0.24, 0.15, 0.25),
            (6, 0): (0.15, 0.18, 0.14, 0.17, 0.13, 0.18, 0.14, 0.18),
            (6, 1): (0.13, 0.18, 0.15, 0.19, 0.13, 0.17, 0.13, 0.18, 0.09, 0.16),
            (6, 2): (0.16, 0.19, 0.19, 0.22, 0.13, 0.17, 0.12, 0.18),
            (6, 3): (0.16, 0.19, 0.22, 0.24, 0.13, 0.2, 0.12, 0.21),
        },
        "id": {
            (1, 0): (0.07, 0.45, 0.48, 0.72, 0.1, 0.47, 0.12, 0.51),
            (1, 1): (0.03, 0.47, 0.33, 0.57, 0.03, 0.51, 0.03, 0.48, 0.01, 0.3),
            (1, 2): (0.05, 0.46, 0.34, 0.61, 0.04, 0.5, 0.04, 0.5),
            (1, 3): (0.07, 0.47, 0.36, 0.62, 0.05, 0.5, 0.04, 0.52),
            (2, 0): (0.04, 0.37, 0.28, 0.42, 0.08, 0.38, 0.15, 0.38),
            (2, 1): (0.03, 0.39, 0.45, 0.55, 0.03, 0.37, 0.04, 0.36, 0.02, 0.26),
            (2, 2): (0.06, 0.38, 0.31, 0.46, 0.04, 0.39, 0.05, 0.41),
            (2, 3): (0.08, 0.38, 0.29, 0.5, 0.06, 0.41, 0.07, 0.39),
            (3, 0): (0.04, 0.36, 0.25, 0.46, 0.06, 0.36, 0.08, 0.36),
            (3, 1): (0.03, 0.36, 0.31, 0.47, 0.03, 0.36, 0.04, 0.36, 0.02, 0.25),
            (3, 2): (0.05, 0.36, 0.25, 0.46, 0.04, 0.36, 0.06, 0.37),
            (3, 3): (0.07, 0.37, 0.3, 0.48, 0.06, 0.36, 0.07, 0.36),
            (4, 0): (0.03, 0.34, 0.26, 0.4, 0.06, 0.32, 0.06, 0.34),
            (4, 1): (0.03, 0.33, 0.27, 0.4, 0.03, 0.32, 0.04, 0.32, 0.02, 0.21),
            (4, 2): (0.05, 0.34, 0.28, 0.38, 0.04, 0.32, 0.05, 0.33),
            (4, 3): (0.07, 0.33, 0.34, 0.43, 0.07, 0.33, 0.07, 0.34),
            (5, 0): (0.04, 0.33, 0.31, 0.38, 0.05, 0.3, 0.05, 0.3),
            (5, 1): (0.03, 0.32, 0.26, 0.41, 0.03, 0.3, 0.03, 0.3, 0.02, 0.19),
            (5, 2): (0.05, 0.32, 0.29, 0.36, 0.04, 0.29, 0.06, 0.3),
            (5, 3): (0.08, 0.31, 0.32, 0.41, 0.07, 0.32, 0.08, 0.3),
            (6, 0): (0.04, 0.23, 0.17, 0.25, 0.05, 0.22, 0.06, 0.22),
            (6, 1): (0.04, 0.23, 0.18, 0.29, 0.04, 0.22, 0.04, 0.22, 0.02, 0.14),
            (6, 2): (0.07, 0.24, 0.31, 0.35, 0.06, 0.23, 0.06, 0.23),
            (6, 3): (0.09, 0.24, 0.39, 0.43, 0.09, 0.23, 0.1, 0.24),
        },
    },
    "fetch": {
        "ik": {
            (1, 0): (0.94, 0.96, 0.93, 0.95, 1.0, 1.01, 2.14, 2.14, 0.61, 0.92),
            (1, 1): (0.95, 0.96, 0.93, 0.95, 0.97, 0.98, 1.26, 1.26),
            (1, 2): (0.92, 0.96, 0.93, 0.95, 0.95, 0.97, 1.17, 1.17),
            (1, 3): (0.94, 0.95, 0.93, 0.95, 0.95, 0.97, 2.5, 2.5),
            (2, 0): (0.97, 0.98, 0.9, 0.91, 1.01, 1.02, 1.06, 1.06, 0.71, 0.9),
            (2, 1): (0.97, 0.97, 0.96, 0.96, 0.97, 0.97, 1.42, 1.42),
            (2, 2): (0.96, 0.98, 0.92, 0.92, 1.0, 1.01, 1.12, 1.12),
            (2, 3): (0.95, 0.97, 0.92, 0.94, 0.98, 0.99, 1.14, 1.14),
            (3, 0): (1.05, 1.05, 0.91, 0.93, 0.99, 0.98, 1.08, 1.08, 0.72, 0.89),
            (3, 1): (1.0, 1.0, 0.9, 0.92, 1.02, 1.02, 1.06, 1.06),
            (3, 2): (1.02, 1.03, 0.91, 0.93, 1.04, 1.02, 1.02, 1.02),
            (3, 3): (1.02, 1.05, 0.9, 0.92, 0.98, 1.02, 1.1, 1.1),
            (4, 0): (1.04, 1.05, 0.9, 0.91, 0.99, 0.99, 1.19, 1.19, 0.74, 0.89),
            (4, 1): (0.99, 1.0, 0.92, 0.94, 1.0, 1.04, 1.15, 1.15),
            (4, 2): (1.0, 1.02, 0.9, 0.93, 1.02, 1.05, 1.22, 1.22),
            (4, 3): (1.0, 1.03, 0.91, 0.92, 1.02, 1.04, 1.2, 1.2),
            (5, 0): (0.98, 1.0, 0.93, 0.94, 1.04, 1.05, 1.15, 1.15, 0.76, 0.89),
            (5, 1): (1.0, 1.04, 0.91, 0.92, 1.01, 1.03, 1.13, 1.13),
            (5, 2): (1.03, 1.05, 0.92, 0.94, 1.07, 1.1, 1.08, 1.08),
            (5, 3): (0.99, 1.01, 0.9, 0.92, 1.0, 1.03, 1.18, 1.18),
            (6, 0): (1.0, 1.04, 0.91, 0.93, 1.01, 1.07, 1.15, 1.15, 0.73, 0.9),
            (6, 1): (1.02, 1.07, 0.92, 0.94, 0.97, 1.0, 1.17, 1.17),
            (6, 2): (0.99, 1.02, 0.9, 0.92, 0.99, 1.03, 1.16, 1.16),
            (6, 3): (1.03, 1.06, 0.9, 0.93, 1.02, 1.06, 1.08, 1.08),
        },
        "id": {
            (1, 0): (2.77, 13.43, 15.46, 14.32, 2.88, 13.65, 3.51, 13.66, 1.4, 14.22),
            (1, 1): (2.16, 13.45, 16.6, 13.84, 2.45, 13.95, 2.94, 13.39),
            (1, 2): (2.5, 13.5, 14.43, 13.65, 2.57, 13.83, 2.37, 13.68),
            (1, 3): (2.93, 13.77, 13.58, 14.6, 3.07, 13.89, 2.62, 14.1),
            (2, 0): (2.45, 13.39, 14.89, 13.43, 3.76, 13.27, 3.12, 13.31, 1.45, 13.6),
            (2, 1): (2.06, 13.24, 12.87, 13.78, 2.61, 13.5, 2.53, 13.27),
            (2, 2): (2.54, 13.26, 14.58, 13.61, 2.65, 13.55, 2.43, 13.36),
            (2, 3): (3.02, 13.49, 14.31, 13.7, 3.06, 13.54, 2.76, 13.4),
            (3, 0): (2.49, 13.18, 14.25, 13.44, 2.89, 12.88, 3.21, 12.97, 1.5, 13.23),
            (3, 1): (2.29, 13.31, 13.41, 13.23, 2.48, 13.0, 2.81, 13.11),
            (3, 2): (2.54, 12.9, 13.54, 13.29, 2.85, 13.17, 2.51, 13.17),
            (3, 3): (3.08, 12.99, 13.39, 13.38, 3.41, 13.38, 3.25, 13.24),
            (4, 0): (2.42, 13.12, 13.19, 13.28, 2.68, 12.79, 3.16, 12.85, 1.6, 13.07),
            (4, 1): (2.3, 12.99, 13.17, 13.28, 2.59, 13.13, 2.71, 12.83),
            (4, 2): (2.61, 12.89, 13.3, 13.43, 3.2, 13.25, 2.66, 13.13),
            (4, 3): (3.28, 12.87, 12.29, 13.43, 3.67, 13.18, 3.19, 12.96),
            (5, 0): (2.47, 12.83, 13.38, 13.33, 2.93, 12.88, 3.19, 12.81, 1.63, 12.92),
            (5, 1): (2.51, 12.8, 13.31, 13.22, 2.65, 12.67, 2.79, 12.97),
            (5, 2): (2.99, 12.84, 12.71, 13.21, 3.68, 12.96, 3.06, 12.9),
            (5, 3): (3.34, 12.76, 12.35, 13.44, 3.77, 13.06, 3.38, 12.83),
            (6, 0): (3.11, 12.91, 13.58, 13.47, 3.02, 12.87, 3.51, 12.7, 2.04, 13.01),
            (6, 1): (2.92, 12.89, 13.57, 13.6, 3.35, 12.91, 3.46, 12.94),
            (6, 2): (2.99, 12.94, 12.85, 13.37, 4.14, 13.16, 3.31, 12.92),
            (6, 3): (3.79, 13.01, 13.19, 13.33, 4.31, 13.04, 3.94, 12.84),
        },
    },
}
PAPER_ANALYTICAL = {"mico": 0.4082, "fetch": 40.00}   # section 4.3: the analytical model's ID RMSE
PAPER_INFER_MS = 0.17                                 # one prediction of the generator


def paper_results() -> dict:
    """Tables 4/5 in the shape of :func:`sweep_table` (σ = Dev × 0.2; Base at σ None)."""
    out: dict = {}
    for robot, tasks in PAPER_TABLES.items():
        for task, rows in tasks.items():
            t = out.setdefault(robot, {}).setdefault(task, {m: {} for m in (*GANS, BASE)})
            for (da, dev), v in rows.items():
                for j, m in enumerate(GANS):
                    t[m][(da, round(dev * DEV_STEP, 10))] = (v[2 * j], v[2 * j + 1])
                if len(v) == 10:
                    t[BASE][(da, None)] = (v[8], v[9])
    return out


# -- the scorecard ------------------------------------------------------------------------------
# The quantities of the claims. Each function reads a table of the shape of sweep_table (an
# array of one RMSE per seed in every cell) or of paper_results (one number a cell: the paper's
# Tables 4/5, from which each claim's paper_value is computed by the same function). "Best" is
# the lowest test RMSE over the cells named (over σ, and over sizes unless one is given), read
# per seed, as the paper reads its own tables (the bold entries). Numbers behind the thresholds,
# all fixed before any run (the paper's words they come from are quoted at each claim below):
SIMILAR = 0.10      # "similar" for one pair: within 10 % (section 4.3: Fetch IK, 0.91 vs 0.89 is "similar")
ALL_SIMILAR = 0.25  # "all ... similar": the five methods' bests within 25 % (section 4.3 calls 12.5 % on the
                    # MICO IK at Da6 and 19 % on the Fetch IK, 0.89 to 1.06, "similar")
MOST = 0.5          # "most": more than half
ALMOST_ALL = 0.9    # "almost all trials" (section 4.3, Fetch ID), read as nine in ten
FALLING = 0.75      # beyond the paper: the error falls with the data for at least 3 in 4 (robot, task, method)


def _v(x) -> np.ndarray:
    return np.atleast_1d(np.asarray(x, dtype=float))


def _sizes(T, robot, task) -> list:
    return sorted({k[0] for k in T[robot][task][BASE]})


def _sigmas(T, robot, task) -> list:
    return sorted({k[1] for m in GANS for k in T[robot][task].get(m, {})})


def best_rmse(T, robot, task, methods, size=None, part: int = 1) -> np.ndarray | None:
    """Per seed, the lowest RMSE (``part`` 0: validation, 1: test) of ``methods`` over their
    cells (over σ, and over sizes unless ``size``); None when the table has no such cell."""
    vals = [_v(v[part]) for m in methods for k, v in T[robot][task].get(m, {}).items()
            if size is None or k[0] == size]
    return np.min(np.vstack(vals), axis=0) if vals else None


def best_test(T, robot, task, methods, size=None) -> np.ndarray | None:
    return best_rmse(T, robot, task, methods, size, 1)


def best_val(T, robot, task, methods, size=None) -> np.ndarray | None:
    return best_rmse(T, robot, task, methods, size, 0)


def _methods(T, robot, task) -> list:
    return [m for m in (*GANS, BASE) if T[robot][task].get(m)]


def analytical_ratios(T, robot, analytical: float) -> dict:
    """{method: its best ID test RMSE / the analytical model's}: below 1 where the method is better."""
    return {m: best_test(T, robot, "id", [m]) / float(analytical) for m in _methods(T, robot, "id")}


def smallest_size_bests(T, robot="mico", task="ik") -> dict:
    """{method: its best test RMSE at the smallest data size}."""
    s0 = _sizes(T, robot, task)[0]
    return {m: best_test(T, robot, task, [m], s0) for m in _methods(T, robot, task)}


def advantage(T, robot, task, size, method="GAN") -> np.ndarray | None:
    """(Base − ``method``) / Base test RMSE at ``size``, per seed: > 0 where the GAN is ahead."""
    b, g = best_test(T, robot, task, [BASE], size), best_test(T, robot, task, [method], size)
    return None if g is None else (b - g) / b


def advantage_shrinks(T, robot="mico", task="ik") -> dict:
    """The GAN's advantage over the baseline at the smallest size, and how much of it is gone at
    the largest. With a single size both are None: a claim about a change with the data size
    cannot be decided on one size (it is untestable, not failed on its first half)."""
    s = _sizes(T, robot, task)
    if len(s) < 2:
        return {"advantage at the smallest size": None, "shrink, smallest minus largest size": None}
    a0, a1 = advantage(T, robot, task, s[0]), advantage(T, robot, task, s[-1])
    return {"advantage at the smallest size": a0,
            "shrink, smallest minus largest size": None if a0 is None or a1 is None else a0 - a1}


def spread_at_largest(T, robot="mico", task="ik") -> np.ndarray:
    """Per seed, the highest over the lowest of the methods' best test RMSEs at the largest size, − 1."""
    s = _sizes(T, robot, task)[-1]
    vals = np.vstack([best_test(T, robot, task, [m], s) for m in _methods(T, robot, task)])
    return vals.max(axis=0) / vals.min(axis=0) - 1


def base_leads(T, robot="mico", task="id") -> dict:
    """{"Da#": (best GAN − Base) / Base test RMSE at that size}: > 0 where the baseline is ahead of every GAN."""
    out = {}
    for s in _sizes(T, robot, task):
        b, g = best_test(T, robot, task, [BASE], s), best_test(T, robot, task, GANS, s)
        out[f"Da{s}"] = None if g is None else (g - b) / b
    return out


def gan_vs_base(T, robot="fetch", task="ik") -> np.ndarray:
    """The best GAN's test RMSE relative to the baseline's best, − 1 (both over the whole table)."""
    return best_test(T, robot, task, GANS) / best_test(T, robot, task, [BASE]) - 1


def gan_runs_ahead(T, robot="fetch", task="id") -> np.ndarray | None:
    """Per seed, the fraction of GAN cells (method × σ × size) whose test RMSE is below the
    baseline's at the same size (and seed)."""
    base = {k[0]: _v(v[1]) for k, v in T[robot][task][BASE].items()}
    wins = [_v(v[1]) < base[k[0]] for m in GANS for k, v in T[robot][task].get(m, {}).items()]
    return np.mean(np.vstack(wins), axis=0) if wins else None


def hidden_overfitting(T) -> np.ndarray:
    """Per seed, the fraction of (robot, task, size) groups where the baseline's validation RMSE
    is much lower than the best GAN's (below it by more than SIMILAR) while its test RMSE is
    similar or worse (not below the best GAN's by more than SIMILAR)."""
    hits = []
    for robot in T:
        for task in T[robot]:
            for s in _sizes(T, robot, task):
                bv, bt = best_val(T, robot, task, [BASE], s), best_test(T, robot, task, [BASE], s)
                gv, gt = best_val(T, robot, task, GANS, s), best_test(T, robot, task, GANS, s)
                if gv is not None:
                    hits.append((bv < (1 - SIMILAR) * gv) & (bt >= (1 - SIMILAR) * gt))
    return np.mean(np.vstack(hits), axis=0)


def error_falls(T) -> np.ndarray | None:
    """Per seed, the fraction of (robot, task, method) whose best test RMSE at the largest size is
    below that at the smallest; None when a task has a single size."""
    falls = []
    for robot in T:
        for task in T[robot]:
            s = _sizes(T, robot, task)
            if len(s) < 2:
                return None
            for m in _methods(T, robot, task):
                falls.append(best_test(T, robot, task, [m], s[-1]) < best_test(T, robot, task, [m], s[0]))
    return np.mean(np.vstack(falls), axis=0)


def sigma_curve(T, robot, task, method) -> dict:
    """σ → the method's test RMSE averaged over the sizes and the seeds."""
    cells = T[robot][task].get(method, {})
    return {sg: float(np.mean([np.mean(_v(v[1])) for k, v in cells.items() if k[1] == sg]))
            for sg in _sigmas(T, robot, task) if any(k[1] == sg for k in cells)}


def sigma_choice(T, robot="fetch", task="id") -> tuple[dict, dict]:
    """The σ grid of the GANs that ran at every σ of it and every size: per seed, the geometric
    mean of their test RMSEs (over those methods and the sizes) at the smallest σ, the largest
    σ and the interior σ with the lowest seed mean. ({} with fewer than three σ or no such
    GAN.) Also {methods, sigmas, interior, best σ of each such method}."""
    sig, sizes = _sigmas(T, robot, task), _sizes(T, robot, task)
    methods = [m for m in GANS if all((s, sg) in T[robot][task].get(m, {}) for s in sizes for sg in sig)]
    info = {"methods": methods, "sigmas": sig, "interior": None,
            "best": {m: min(sigma_curve(T, robot, task, m).items(), key=lambda kv: kv[1])[0] for m in methods}}
    if len(sig) < 3 or not methods:
        return {}, info
    curve = {sg: np.exp(np.mean(np.vstack([np.log(_v(T[robot][task][m][(s, sg)][1]))
                                           for m in methods for s in sizes]), axis=0)) for sg in sig}
    info["interior"] = min(sig[1:-1], key=lambda sg: float(np.mean(curve[sg])))
    return {"interior": curve[info["interior"]], "smallest σ": curve[sig[0]], "largest σ": curve[sig[-1]]}, info


# -- the claims (section 4.3 unless said), declared before any run ---------------------------------
def _paper_value(x):
    """A quantity of the paper's tables (one number a cell) as a plain value for paper_value."""
    if isinstance(x, dict):
        return [_paper_value(v) for v in x.values()]
    return None if x is None else float(f"{float(_v(x)[0]):.4g}")


_PAPER = paper_results()
_ORDER = "BiGAN, DualGAN, GAN, LSGAN, Base"

CLAIMS = (
    # "For ID, the analytical model, which uses the mass properties estimated from CAD, performed the
    # worst with an RMSE of 0.4082 Nm"; Fetch: "The analytical model achieved an RMSE of 40.00" against
    # bests of 12.67-13.21. Tested method by method (each one's best below the analytical model).
    *(C.Every(f"analytical_worst_{robot}",
              f"{robot.upper() if robot == 'mico' else 'Fetch'} ID: the analytical (CAD) model is worse than each "
              f"method: every method's best test RMSE over the analytical model's is below 1 ({_ORDER})",
              paper_value=_paper_value(analytical_ratios(_PAPER, robot, PAPER_ANALYTICAL[robot])),
              op="<", threshold=1.0) for robot in ROBOTS),
    # "In solving the IK task of the MICO robotic manipulator, the proposed method, GANs, achieved the
    # best performance when using the dataset in the least size" (GANs = the CGAN column, bold at Da1).
    C.Choice("mico_ik_gans_beat_base_smallest",
             "MICO IK: at the smallest data size the GAN (CGAN, eq. 8) has the lowest test RMSE of the five "
             "methods, the baseline included",
             paper_value="GAN", expected="GAN", better="lower"),
    # "As the size of the dataset used for training increases, this advantage becomes smaller": an
    # advantage at the smallest size, and less of it at the largest.
    C.Every("mico_ik_advantage_shrinks",
            "MICO IK: the GAN's advantage over the baseline ((Base − GAN) / Base test RMSE) is positive at "
            "the smallest size and smaller at the largest",
            paper_value=_paper_value(advantage_shrinks(_PAPER)), op=">", threshold=0.0),
    # "All the proposed methods and the baseline achieved similar performance when using the whole dataset"
    C.Threshold("mico_ik_all_similar_at_full",
                f"MICO IK: with the most data all five methods are similar: the highest best test RMSE is at "
                f"most {ALL_SIMILAR:.0%} above the lowest",
                paper_value=_paper_value(spread_at_largest(_PAPER)), op="<=", threshold=ALL_SIMILAR),
    # "In solving the ID task of the MICO robotic manipulator, the baseline methods slightly outperformed
    # all the proposed methods" (Table 4: at every size).
    C.Every("mico_id_base_ahead",
            "MICO ID: at every data size the baseline's test RMSE is below every GAN's ((best GAN − Base) / "
            "Base above 0)",
            paper_value=_paper_value(base_leads(_PAPER)), op=">", threshold=0.0),
    # "In solving the IK task of the Fetch robotic manipulator, the proposed methods achieved similar
    # performance as the baseline. DualGANs ... 0.91 while the baseline methods gained the least loss of 0.89"
    C.Band("fetch_ik_similar",
           f"Fetch IK: the best GAN is similar to the baseline (best test RMSEs within {SIMILAR:.0%}: the "
           f"ratio − 1 in ±{SIMILAR:.0%})",
           paper_value=_paper_value(gan_vs_base(_PAPER)), lo=-SIMILAR, hi=SIMILAR),
    # "In solving the ID task of the Fetch robotic manipulator, almost all trials of the proposed methods
    # performed better in the test evaluation than the baseline method" (its own Table 5: 61 of 96).
    C.Threshold("fetch_id_most_gan_runs_ahead",
                f"Fetch ID: almost all GAN runs (at least {ALMOST_ALL:.0%} of the method × σ × size cells) have a "
                f"lower test RMSE than the baseline at the same size; most (over {MOST:.0%}) is partial",
                paper_value=_paper_value(gan_runs_ahead(_PAPER)), op=">=", threshold=ALMOST_ALL, direction=MOST),
    # "the baseline method has a much lower loss in the validation dataset than the proposed methods even
    # if it performs similarly or worse in the test dataset. This 'hidden' overfitting ..."
    C.Threshold("hidden_overfitting",
                f"'Hidden overfitting': in most (robot, task, size) groups the baseline's validation RMSE is much "
                f"lower than the best GAN's (by more than {SIMILAR:.0%}) while its test RMSE is similar or worse "
                f"(not lower by more than {SIMILAR:.0%})",
                paper_value=_paper_value(hidden_overfitting(_PAPER)), op=">", threshold=MOST),
    # not said in words by the paper (its tables show it): a check of the sweep itself
    C.Threshold("error_falls_with_size",
                f"Beyond the paper: the best test RMSE at the largest size is below that at the smallest for at "
                f"least {FALLING:.0%} of (robot, task, method)",
                beyond=True, op=">=", threshold=FALLING),
    # "in the ID task of the Fetch robotic manipulator, a 'suitable' standard deviation gained the best
    # performance compared to the same methods with either too large or too small standard deviation"
    C.Choice("intermediate_sigma_fetch_id",
             "Fetch ID: an interior σ of the grid gives the GANs a lower test RMSE than both the smallest and "
             "the largest σ (geometric mean over the GANs run at every σ and over the sizes), beyond the seed "
             "spread",
             paper_value="smallest σ", expected="interior", better="lower"),
)
_C = {c.id: c for c in CLAIMS}


def _seeded(x):
    """An engine quantity: one value per seed (a list), a dict of them, or None."""
    if isinstance(x, dict):
        return {k: _seeded(v) for k, v in x.items()}
    return None if x is None else [float(v) for v in _v(x)]


def _means(d: dict, fmt="{:.4g}") -> str:
    return ", ".join(f"{k} {fmt.format(float(np.mean(v)))}" for k, v in d.items() if v is not None)


def claims(T: dict, analytical: dict) -> list:
    """The verdicts of :data:`CLAIMS` on our table ``T`` (:func:`sweep_table`: one RMSE per seed
    in each cell, so every quantity is per seed and the engine gives its interval);
    ``analytical``: {robot: the CAD model's ID test RMSE} (deterministic: one test trajectory)."""
    n = len(_v(next(iter(T["mico"]["ik"][BASE].values()))[1]))
    seeds = f"{n} seed{'s' if n != 1 else ''}"
    out = []
    for robot in ROBOTS:
        unit = "N·m" if robot == "mico" else "N·m and N"
        r = analytical_ratios(T, robot, analytical[robot])
        bests = {m: best_test(T, robot, "id", [m]) for m in r}
        out.append(_C[f"analytical_worst_{robot}"].evaluate(_seeded(r), note=(
            f"Analytical model {analytical[robot]:.4g} {unit} (paper {PAPER_ANALYTICAL[robot]:g}); best test RMSE, "
            f"mean over {seeds}: {_means(bests)}.")))

    bests = smallest_size_bests(T)
    s = _sizes(T, "mico", "ik")
    out.append(_C["mico_ik_gans_beat_base_smallest"].evaluate(_seeded(bests), note=(
        f"Best test RMSE (rad) at Da{s[0]}, mean over {seeds}: {_means(bests)}; GANs at σ "
        + ", ".join(f"{m} {'/'.join(f'{x:g}' for x in sorted({k[1] for k in T['mico']['ik'].get(m, {})}))}"
                    for m in GANS if T["mico"]["ik"].get(m)) + " (paper: GAN 0.39, Base 0.54).")))

    adv = advantage_shrinks(T)
    a = {k: advantage(T, "mico", "ik", k) for k in (s[0], s[-1])}
    note = ("(Base − GAN) / Base test RMSE, mean over " + seeds + ": "
            + ", ".join(f"Da{k} {np.mean(v):+.3f}" for k, v in a.items() if v is not None)
            + (" (paper Da1 +0.278, Da6 −0.062)." if len(s) > 1 else "; a single data size: no change to measure."))
    out.append(_C["mico_ik_advantage_shrinks"].evaluate(_seeded(adv), note=note))

    bests = {m: best_test(T, "mico", "ik", [m], s[-1]) for m in _methods(T, "mico", "ik")}
    out.append(_C["mico_ik_all_similar_at_full"].evaluate(_seeded(spread_at_largest(T)), note=(
        f"Values: the spread per seed. Best test RMSE (rad) at Da{s[-1]}, mean over {seeds}: {_means(bests)} "
        f"(paper at Da6: 0.16 to 0.18).")))

    s_id = _sizes(T, "mico", "id")
    out.append(_C["mico_id_base_ahead"].evaluate(_seeded(base_leads(T)), note=(
        f"Base / best GAN test RMSE (N·m) by size, means over {seeds}: "
        + ", ".join(f"Da{k} {np.mean(best_test(T, 'mico', 'id', [BASE], k)):.4g} / "
                    f"{np.mean(best_test(T, 'mico', 'id', GANS, k)):.4g}" for k in s_id)
        + " (paper Da6: 0.14 / 0.22).")))

    g, b = best_test(T, "fetch", "ik", GANS), best_test(T, "fetch", "ik", [BASE])
    out.append(_C["fetch_ik_similar"].evaluate(_seeded(gan_vs_base(T)), note=(
        f"Best test RMSE (rad and m, pooled), mean over {seeds}: GANs {np.mean(g):.4g}, Base {np.mean(b):.4g} "
        f"(paper 0.91, 0.89).")))

    runs = gan_runs_ahead(T)
    n_cells = sum(len(T["fetch"]["id"].get(m, {})) for m in GANS)
    out.append(_C["fetch_id_most_gan_runs_ahead"].evaluate(_seeded(runs), note=(
        f"Values: the fraction of the {n_cells} GAN cells ahead, per seed. Best test RMSE, mean over {seeds}: "
        f"GANs {np.mean(best_test(T, 'fetch', 'id', GANS)):.4g}, Base {np.mean(best_test(T, 'fetch', 'id', [BASE])):.4g}"
        f" (paper 12.67, 12.92; its own table has 61 of 96 GAN cells ahead, which is 'most', not 'almost all').")))

    n_groups = sum(len(_sizes(T, r, t)) for r in T for t in T[r])
    out.append(_C["hidden_overfitting"].evaluate(_seeded(hidden_overfitting(T)), note=(
        f"Values: the fraction of the {n_groups} groups, per seed.")))

    falls = error_falls(T)
    out.append(_C["error_falls_with_size"].evaluate(_seeded(falls), note=(
        "Values: the fraction, per seed, of (robot, task, method). The paper's Tables 4/5 have it for 18 of 20."
        if falls is not None else "This profile's grid has a single data size.")))

    values, info = sigma_choice(T)
    if values:
        note = (f"Interior σ {info['interior']:g} of the grid {', '.join(f'{x:g}' for x in info['sigmas'])}; GANs run "
                f"at every σ: {', '.join(info['methods'])}; each one's best σ (mean over sizes and seeds): "
                + ", ".join(f"{m} {b:g}" for m, b in info["best"].items())
                + ". The paper's Table 5 on average is best at σ = 0, per method at 0.4 for BiGAN and DualGAN and "
                  "at 0 for GAN and LSGAN.")
    else:
        note = (f"This profile runs the GANs on the Fetch ID at σ {', '.join(f'{x:g}' for x in info['sigmas'])}: "
                "no interior σ to compare with the edges.")
    out.append(_C["intermediate_sigma_fetch_id"].evaluate(_seeded(values), note=note))
    return out


# -- tables and figures ---------------------------------------------------------------------------
def _fmt(v) -> str:
    """A table entry: the mean over seeds, 3 significant digits ("" when missing)."""
    if v is None:
        return ""
    m = float(np.mean(v))
    return f"{m:.3g}" if np.isfinite(m) else ""


def table_rows(T: dict, robot: str, paper: dict | None = None):
    """Header and rows of Table 4 (MICO) / 5 (Fetch): per task and "Da#-Dev#", validation and
    test RMSE of each method, ours (the mean over seeds) with the paper's in brackets; the baseline
    on each size's first row; a σ a method did not run at is left empty."""
    paper = paper or paper_results()
    header = ["task", "Da-Dev"] + [f"{m} {part}" for m in (*GANS, BASE) for part in ("val", "test")]
    rows = []
    for task in TASKS:
        ours, theirs = T[robot][task], paper[robot][task]
        for size in _sizes(T, robot, task):
            sigmas = _sigmas(T, robot, task)
            for j, sg in enumerate(sigmas):
                dev = sg / DEV_STEP
                label = f"Da{size}-Dev{dev:g}" if abs(dev - round(dev)) < 1e-9 else f"Da{size}-σ{sg:g}"
                row = [task.upper(), label]
                for m in (*GANS, BASE):
                    key = (size, None) if m == BASE else (size, sg)
                    if m == BASE and j > 0:
                        row += ["", ""]
                        continue
                    o = ours.get(m, {}).get(key)
                    pk = (size, None) if m == BASE else (size, round(sg, 10))
                    p = theirs.get(m, {}).get(pk)
                    for i in (0, 1):
                        cell = _fmt(o[i]) if o else ""
                        row.append(cell + (f" ({_fmt(p[i])})" if p and cell else ""))
                rows.append(row)
    return header, rows


def analytical_rows(analytical: dict, T: dict):
    rows = []
    for robot in ROBOTS:
        best = {m: best_test(T, robot, "id", [m]) for m in (*GANS, BASE)}  # per seed; _fmt shows the mean
        rows.append([robot.upper(), round(analytical[robot]["rmse"], 4), PAPER_ANALYTICAL[robot]]
                    + [_fmt(best[m]) for m in (*GANS, BASE)])
    return (["robot", "analytical (ours)", "analytical (paper)"] + [f"best {m}" for m in (*GANS, BASE)]), rows


COLOURS = {"BiGAN": "C0", "DualGAN": "C1", "GAN": "C2", "LSGAN": "C3", "Base": "k"}
UNITS = {("mico", "ik"): "rad", ("mico", "id"): "N·m", ("fetch", "ik"): "rad, m", ("fetch", "id"): "N·m, N"}


def plot_sizes(T: dict, P: Params, analytical: dict | None = None):
    """RMSE vs data size per method: test (solid, bars from the lowest to the highest seed) and
    validation (dashed), means over seeds, the GANs at the σ with the lowest mean validation RMSE
    at each size; the analytical model for the ID (dotted)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for r, robot in enumerate(ROBOTS):
        for c, task in enumerate(TASKS):
            ax = axes[r, c]
            sizes = _sizes(T, robot, task)
            for m in (*GANS, BASE):
                cells = T[robot][task].get(m, {})
                if not cells:
                    continue
                picks = [min((v for k, v in cells.items() if k[0] == s), key=lambda v: float(np.mean(v[0])))
                         for s in sizes]
                x = [s * P.data_unit for s in sizes]
                test = [_v(p[1]) for p in picks]
                mean = np.array([t.mean() for t in test])
                ax.errorbar(x, mean, yerr=[mean - [t.min() for t in test], [t.max() for t in test] - mean],
                            fmt="-o", color=COLOURS[m], label=m, ms=4, capsize=2)
                ax.plot(x, [float(np.mean(p[0])) for p in picks], "--", color=COLOURS[m], alpha=0.6)
            if task == "id" and analytical:
                ax.axhline(analytical[robot]["rmse"], color="grey", ls=":", label="analytical model (CAD)")
            ax.set_yscale("log")
            ax.set_title(f"{robot.upper()} {task.upper()}")
            ax.set_xlabel("training + validation samples")
            ax.set_ylabel(f"RMSE ({UNITS[(robot, task)]})")
    # one shared legend on the first axes (MICO IK), with every label drawn on any axes once: the
    # analytical model's dotted line is on the ID axes only
    entries = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            entries.setdefault(lab, h)
    axes[0, 0].legend(list(entries.values()), list(entries), fontsize=7,
                      title="solid: test, dashed: validation", title_fontsize=7)
    fig.tight_layout()
    return fig


def plot_sigma(T: dict):
    """Test RMSE (averaged over sizes and seeds) against σ for each GAN (a single marker where a
    method ran at one σ); the baseline's as a line."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(13, 3.2))
    for ax, (robot, task) in zip(axes, [(r, t) for r in ROBOTS for t in TASKS]):
        for m in GANS:
            curve = sigma_curve(T, robot, task, m)
            if curve:
                ax.plot(list(curve), list(curve.values()), "-o", color=COLOURS[m], label=m, ms=4)
        base = np.mean([np.mean(_v(v[1])) for v in T[robot][task][BASE].values()])
        ax.axhline(base, color="k", ls="--", label="Base")
        ax.set_title(f"{robot.upper()} {task.upper()}")
        ax.set_xlabel("generator σ (standardised)")
        ax.set_ylabel(f"test RMSE ({UNITS[(robot, task)]})")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_trajectory(ds: Dataset, robot: str):
    """Figs. 8/10: one post-processed trajectory (joint positions, velocities, torques, end-effector)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(9, 8), sharex=True)
    t = ds.t - ds.t[0]
    for ax, arr, lab in zip(axes, (ds.q, ds.qd, ds.tau, ds.extras["ee"]),
                            ("q (rad" + (", m)" if robot == "fetch" else ")"), "q̇ (rad/s" + (", m/s)" if robot == "fetch" else ")"),
                             "τ (N·m" + (", N)" if robot == "fetch" else ")"), "end effector (m)")):
        for j in range(arr.shape[1]):
            ax.plot(t, arr[:, j], lw=0.8, label=("xyz"[j] if arr.shape[1] == 3 and lab.startswith("end") else f"{j + 1}"))
        ax.set_ylabel(lab)
        ax.legend(fontsize=6, ncol=8, loc="upper right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{robot.upper()}: one trajectory after trimming, moving average and downsampling "
                 f"({len(ds)} samples)")
    fig.tight_layout()
    return fig


def plot_plants(images: dict):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(images), figsize=(5 * len(images), 3.8))
    for ax, (name, img) in zip(np.atleast_1d(axes), images.items()):
        ax.imshow(img)
        ax.axis("off")
        ax.set_title(name)
    fig.tight_layout()
    return fig


def describe_data(trajs: dict, P: Params) -> str:
    """A Markdown table of the simulated trajectories (ours beside the paper's figures)."""
    from ..results import markdown_table

    paper = {"mico": ("6 × 100 waypoints, 8 s, 500 Hz", "~12,000"), "fetch": ("2 × ~600 waypoints, 4 s, 100 Hz", "~60,000")}
    rows = []
    for robot, ts in trajs.items():
        pp = PARAMS[robot]()
        rate = 1 / (pp.dt * pp.record_every)
        rows.append((robot.upper(), f"{len(ts)} × {getattr(P, f'{robot}_waypoints')} waypoints, "
                     f"{pp.segment_time:g} s, {rate:.0f} Hz", paper[robot][0],
                     ", ".join(str(len(d)) for d in ts), paper[robot][1],
                     f"{(len(ts) - 1)} / 1"))
    return markdown_table(("robot", "ours", "paper", "samples per trajectory (ours)", "paper", "train / test"), rows)


STUDY = Study(
    name=NAME,
    title="GANs for the inverse kinematics and dynamics of a MICO and a Fetch arm",
    citation="Learning inverse kinematics and dynamics of a robotic manipulator using generative "
             "adversarial networks, Robotics and Autonomous Systems (doi:10.1016/j.robot.2019.103386); "
             "shared/seeds/05_gan_inverse_kinematics_dynamics.txt",
    params=Params,
    profiles=PROFILES,
    claims=CLAIMS,
)
