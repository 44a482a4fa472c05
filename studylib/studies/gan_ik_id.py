"""Study 05: inverse kinematics and dynamics of a MICO and a Fetch arm learned by GANs.

Paper: "Learning inverse kinematics and dynamics of a robotic manipulator using generative
adversarial networks" (Robotics and Autonomous Systems, doi:10.1016/j.robot.2019.103386;
``shared/seeds/05_gan_inverse_kinematics_dynamics.txt``). Random joint-space waypoints, cubic segments tracked by a controller,
logged joint states, torques and end-effector positions (sections 4.1-4.2) train four GAN
variants (CGAN eq. 8, LSGAN eq. 9, BiGAN eqs. 10-11, DualGAN eqs. 12-13) and a fully connected
baseline, for the IK (end-effector position → joint angles) and the ID ((q, q̇, q̈) → τ), over
data sizes × generator deviations σ (Tables 4 and 5), against the analytical (CAD) model.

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

import hashlib
import time
from dataclasses import asdict, dataclass

import numpy as np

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
               fetch_samples=240, trim_s=2.0, data_unit=200, sizes=(1,), sigmas=(0.2,), hidden=16,
               layers_ik=2, layers_id=2, epochs=3, batch_size=64, critic_steps=1, progress=False),
    "paper": dict(mico_trajectories=6, mico_waypoints=100, mico_samples=12_000, fetch_trajectories=2,
                  fetch_waypoints=600, fetch_samples=60_000, data_unit=10_000, sizes=(1, 2, 3, 4, 5, 6),
                  sigmas=(0.0, 0.2, 0.4, 0.6), hidden=256, layers_ik=3, layers_id=5, epochs=100, critic_steps=5,
                  tune_evals=30),
}

STUDY = Study(
    name=NAME,
    title="GANs for the inverse kinematics and dynamics of a MICO and a Fetch arm",
    citation="Learning inverse kinematics and dynamics of a robotic manipulator using generative "
             "adversarial networks, Robotics and Autonomous Systems (doi:10.1016/j.robot.2019.103386); "
             "shared/seeds/05_gan_inverse_kinematics_dynamics.txt",
    params=Params,
    profiles=PROFILES,
)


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


def grid(P: Params, robots=ROBOTS, tasks=TASKS, methods=None) -> list[dict]:
    """Every cell of the sweep: robot × task × method × size × σ, the baseline once per size
    (σ None). Larger sizes first, so the long cells start early."""
    methods = tuple(METHODS) if methods is None else tuple(methods)
    cells = []
    for size in sorted(P.sizes, reverse=True):
        for robot in robots:
            for task in tasks:
                for m in methods:
                    for sigma in ((None,) if m == BASE else P.sigmas):
                        cells.append(dict(robot=robot, task=task, method=m, size=int(size),
                                          sigma=None if sigma is None else float(sigma)))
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
    net = {**{k: v for k, v in net.items() if k not in TASKS}, "arch": net[cell["task"]]}  # its own task's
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
    networks', the split, the digest of its data and ``cell_fn``'s name, and
    :func:`cell_code_digest`."""
    cache = cache or Cache(P.data_dir or None)
    ns, code = f"{NAME}/cells", cell_code_digest()
    net = net or net_config(P)
    split = {"data_unit": P.data_unit, "val_fraction": P.val_fraction, "seed": P.seed}
    files, digests = {}, {}
    for k, pool in data.items():
        digests[k] = data_digest(pool)
        cache.get_or_make(f"{NAME}/pools", {"data": digests[k]}, lambda pool=pool: pool)
        files[k] = str(cache.paths(f"{NAME}/pools", {"data": digests[k]})[0])
    keys = [dict(_cell_key(c, net, split, digests[(c["robot"], c["task"])], cell_fn), code=code) for c in cells]
    results: list = [None] * len(cells)
    todo = []
    for i, key in enumerate(keys):
        hit = cache.load(ns, key)
        if hit is None:
            todo.append(i)
        else:
            results[i] = _from_arrays(hit)
    if todo:
        items = [{"cell": cells[i], "net": net, "seed": P.seed, "split": split,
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
    """Our Tables 4/5 in the shape of :func:`paper_results`:
    {robot: {task: {method: {(size, sigma): (val_rmse, test_rmse)}}}} (Base at sigma None)."""
    out: dict = {}
    for c, r in zip(cells, results):
        out.setdefault(c["robot"], {}).setdefault(c["task"], {}).setdefault(c["method"], {})[
            (c["size"], c["sigma"])] = (r["val_rmse"], r["test_rmse"])
    return out


def table_metrics(table: dict) -> dict:
    """The table as plain nested dicts for results.json: method → "Da{size}-s{σ}" → [val, test]."""
    return {robot: {task: {m: {_label(k): list(v) for k, v in cells.items()} for m, cells in methods.items()}
                    for task, methods in tasks.items()} for robot, tasks in table.items()}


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
# Thresholds that decide "holds", fixed before any sweep ran (the same functions score the
# paper's own tables: the paper_value of each claim).
MOST = 0.5          # "most": more than this fraction
FALLING = 0.75      # test error falls with data size in at least this fraction of (robot, task, method)
SIMILAR = 0.10      # "similar": within 10 %
ALL_SIMILAR = 0.25  # "all similar" at the largest size: worst best / best best ≤ 1.25


def _sizes(T, robot, task):
    return sorted({k[0] for k in T[robot][task][BASE]})


def _sigmas(T, robot, task):
    return sorted({k[1] for m in GANS for k in T[robot][task].get(m, {})})


def best_test(T, robot, task, methods, size=None) -> float:
    """The lowest test RMSE of ``methods`` (over σ, and over sizes unless ``size``)."""
    vals = [v[1] for m in methods for k, v in T[robot][task].get(m, {}).items() if size is None or k[0] == size]
    return float(min(vals)) if vals else float("nan")


def best_val(T, robot, task, methods, size=None) -> float:
    vals = [v[0] for m in methods for k, v in T[robot][task].get(m, {}).items() if size is None or k[0] == size]
    return float(min(vals)) if vals else float("nan")


def analytical_worst(T, robot, analytical: float) -> tuple[list, bool]:
    """[analytical, the worst method's best test RMSE]: the model is worst if above it."""
    worst = max(best_test(T, robot, "id", [m]) for m in (*GANS, BASE))
    return [analytical, worst], analytical > worst


def gans_beat_base_smallest(T, robot="mico", task="ik") -> tuple[list, bool]:
    s = _sizes(T, robot, task)[0]
    g, b = best_test(T, robot, task, GANS, s), best_test(T, robot, task, [BASE], s)
    return [g, b], g < b


def advantage(T, robot, task, size) -> float:
    """(Base − best GAN) / Base test RMSE at ``size``: > 0 when a GAN is ahead."""
    b = best_test(T, robot, task, [BASE], size)
    return (b - best_test(T, robot, task, GANS, size)) / b


def advantage_shrinks(T, robot="mico", task="ik") -> tuple[list, bool | None]:
    s = _sizes(T, robot, task)
    if len(s) < 2:
        return [], None
    a0, a1 = advantage(T, robot, task, s[0]), advantage(T, robot, task, s[-1])
    return [a0, a1], a1 < a0


def base_ahead(T, robot="mico", task="id") -> tuple[list, bool]:
    """Fraction of sizes at which the baseline's test RMSE is below every GAN's."""
    s = _sizes(T, robot, task)
    ahead = [best_test(T, robot, task, [BASE], k) < best_test(T, robot, task, GANS, k) for k in s]
    return [float(np.mean(ahead)), best_test(T, robot, task, [BASE]), best_test(T, robot, task, GANS)], \
        float(np.mean(ahead)) > MOST


def gan_runs_ahead(T, robot="fetch", task="id") -> tuple[list, bool]:
    """Fraction of GAN cells whose test RMSE is below the baseline's at the same size."""
    base = {k[0]: v[1] for k, v in T[robot][task][BASE].items()}
    wins = [v[1] < base[k[0]] for m in GANS for k, v in T[robot][task].get(m, {}).items()]
    frac = float(np.mean(wins)) if wins else float("nan")
    return [frac, len(wins)], frac > MOST


def hidden_overfitting(T) -> tuple[list, bool]:
    """Fraction of (robot, task, size) groups where the baseline has the lowest validation RMSE
    of all methods while its test RMSE is no better than the best GAN's by more than SIMILAR."""
    hits = []
    for robot in T:
        for task in T[robot]:
            for s in _sizes(T, robot, task):
                bv, bt = best_val(T, robot, task, [BASE], s), best_test(T, robot, task, [BASE], s)
                gv, gt = best_val(T, robot, task, GANS, s), best_test(T, robot, task, GANS, s)
                hits.append(bool(bv < gv and bt >= (1 - SIMILAR) * gt))
    frac = float(np.mean(hits))
    return [frac, len(hits)], frac > MOST


def error_falls(T) -> tuple[list, bool | None]:
    """Fraction of (robot, task, method) whose best test RMSE at the largest size is below that at
    the smallest."""
    falls = []
    for robot in T:
        for task in T[robot]:
            s = _sizes(T, robot, task)
            if len(s) < 2:
                return [], None
            for m in (*GANS, BASE):
                if T[robot][task].get(m):
                    falls.append(best_test(T, robot, task, [m], s[-1]) < best_test(T, robot, task, [m], s[0]))
    frac = float(np.mean(falls))
    return [frac, len(falls)], frac >= FALLING


def sigma_curve(T, robot, task, method) -> dict:
    """σ → the method's test RMSE averaged over the sizes."""
    cells = T[robot][task].get(method, {})
    return {sg: float(np.mean([v[1] for k, v in cells.items() if k[1] == sg])) for sg in _sigmas(T, robot, task)}


def intermediate_sigma(T, robot="fetch", task="id") -> tuple[list, bool | None]:
    """Fraction of GAN methods whose best σ (test RMSE averaged over sizes) is neither the
    smallest nor the largest σ of the grid."""
    sig = _sigmas(T, robot, task)
    if len(sig) < 3:
        return [], None
    best = [min(sigma_curve(T, robot, task, m).items(), key=lambda kv: kv[1])[0] for m in GANS
            if T[robot][task].get(m)]
    inside = [sig[0] < b < sig[-1] for b in best]
    return [float(np.mean(inside)), best], float(np.mean(inside)) > MOST


def similar_to_base(T, robot="fetch", task="ik") -> tuple[list, bool]:
    g, b = best_test(T, robot, task, GANS), best_test(T, robot, task, [BASE])
    return [g, b], abs(g - b) <= SIMILAR * b


def all_similar_at_largest(T, robot="mico", task="ik") -> tuple[list, bool]:
    s = _sizes(T, robot, task)[-1]
    vals = [best_test(T, robot, task, [m], s) for m in (*GANS, BASE)]
    return [min(vals), max(vals)], max(vals) <= (1 + ALL_SIMILAR) * min(vals)


def _r(v):
    if isinstance(v, float):
        return round(v, 4)
    if isinstance(v, (list, tuple)):
        return [_r(x) for x in v]
    return v


def claims(T: dict, analytical: dict, paper: dict | None = None) -> list[dict]:
    """The scorecard: each claim scored on our table ``T`` and, for its paper_value, on the paper's
    own Tables 4/5 by the same function. ``analytical``: {robot: ID RMSE of the CAD model}."""
    paper = paper or paper_results()
    out = []

    def add(id, claim, fn, *args, note_fn=None, paper_args=None, ours_args=None):
        p_val, p_holds = fn(paper, *(paper_args or args))
        o_val, o_holds = fn(T, *(ours_args or args))
        if o_holds is None:
            out.append(dict(id=id, claim=claim, paper_value=_r(p_val), ours=[], holds=False,
                            note="Not evaluable: this profile's grid has too few sizes or σ values."))
            return
        note = note_fn(o_val, o_holds, p_val) if note_fn else ""
        out.append(dict(id=id, claim=claim, paper_value=_r(p_val), ours=_r(o_val), holds=bool(o_holds), note=note))

    for robot in ROBOTS:
        unit = "N·m" if robot == "mico" else "N·m and N (torso)"
        p_val, _ = analytical_worst(paper, robot, PAPER_ANALYTICAL[robot])
        o_val, o_holds = analytical_worst(T, robot, analytical[robot])
        out.append(dict(
            id=f"analytical_worst_{robot}",
            claim=f"{robot.upper()} ID: the analytical (CAD) model has a higher test RMSE than every method's best",
            paper_value=_r(p_val), ours=_r(o_val), holds=bool(o_holds),
            note=f"Values: [analytical, the worst method's best] test RMSE in {unit}; the analytical model is "
                 f"{o_val[0] / o_val[1]:.2f}× it (the paper's {p_val[0] / p_val[1]:.2f}×)."))
    add("mico_ik_gans_beat_base_smallest",
        "MICO IK: at the smallest data size a GAN has a lower test RMSE than the baseline",
        gans_beat_base_smallest, "mico", "ik",
        note_fn=lambda v, h, p: "Values: [best GAN, Base] test RMSE (rad) at the smallest size.")
    add("mico_ik_advantage_shrinks",
        "MICO IK: the GANs' advantage over the baseline shrinks as the data grow",
        advantage_shrinks, "mico", "ik",
        note_fn=lambda v, h, p: "Values: (Base − best GAN) / Base test RMSE at the smallest and the largest size."
        + (" Here the GANs trail the baseline at both sizes and their deficit shrinks as the data grow."
           if v[0] < 0 and v[1] < 0 and v[1] > v[0] else ""))
    add("mico_ik_all_similar_at_full",
        f"MICO IK: with the most data all methods are similar (best test RMSEs within {ALL_SIMILAR:.0%})",
        all_similar_at_largest, "mico", "ik",
        note_fn=lambda v, h, p: "Values: [lowest, highest] of the methods' best test RMSE (rad) at the largest size"
        f" (spread {v[1] / v[0] - 1:.0%}; the paper's {p[1] / p[0] - 1:.0%}).")
    add("mico_id_base_ahead",
        "MICO ID: the baseline is ahead of every GAN on test at most data sizes",
        base_ahead, "mico", "id",
        note_fn=lambda v, h, p: "Values: [fraction of sizes, Base best, best GAN] (N·m).")
    add("fetch_ik_similar",
        f"Fetch IK: the best GAN is similar to the baseline (test RMSE within {SIMILAR:.0%})",
        similar_to_base, "fetch", "ik",
        note_fn=lambda v, h, p: "Values: [best GAN, Base best] test RMSE (rad and m, pooled).")
    add("fetch_id_most_gan_runs_ahead",
        "Fetch ID: most GAN runs have a lower test RMSE than the baseline at the same data size",
        gan_runs_ahead, "fetch", "id",
        note_fn=lambda v, h, p: "Values: [fraction of GAN cells ahead, number of GAN cells]. Best test RMSE: GANs "
        f"{best_test(T, 'fetch', 'id', GANS):.4g}, Base {best_test(T, 'fetch', 'id', [BASE]):.4g} "
        f"(paper {best_test(paper, 'fetch', 'id', GANS):.4g}, {best_test(paper, 'fetch', 'id', [BASE]):.4g}).")
    add("hidden_overfitting",
        f"'Hidden overfitting': the baseline has the lowest validation RMSE while its test RMSE is not "
        f"better than the best GAN's by more than {SIMILAR:.0%}, in most (robot, task, size) groups",
        hidden_overfitting,
        note_fn=lambda v, h, p: "Values: [fraction of groups, number of groups].")
    add("error_falls_with_size",
        f"Test error falls with data size (largest vs smallest size) for at least {FALLING:.0%} of "
        "(robot, task, method)",
        error_falls,
        note_fn=lambda v, h, p: "Values: [fraction, number of (robot, task, method)].")
    add("intermediate_sigma_fetch_id",
        "Fetch ID: an intermediate σ is best (neither the smallest nor the largest of the grid) for most GANs",
        intermediate_sigma, "fetch", "id",
        note_fn=lambda v, h, p: "Values: [fraction of GAN methods, each one's best σ] (test RMSE averaged over "
                                "sizes). The paper's own Table 5 meets it only half-way: best σ "
                                + ", ".join(f"{m} {b:g}" for m, b in zip(GANS, p[1])) + ".")
    return out


# -- tables and figures ---------------------------------------------------------------------------
def _fmt(v) -> str:
    return "" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{v:.3g}"


def table_rows(T: dict, robot: str, paper: dict | None = None):
    """Header and rows of Table 4 (MICO) / 5 (Fetch): per task and "Da#-Dev#", validation and
    test RMSE of each method, ours with the paper's in brackets; the baseline on each size's first row."""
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
        best = {m: best_test(T, robot, "id", [m]) for m in (*GANS, BASE)}
        rows.append([robot.upper(), round(analytical[robot]["rmse"], 4), PAPER_ANALYTICAL[robot]]
                    + [_fmt(best[m]) for m in (*GANS, BASE)])
    return (["robot", "analytical (ours)", "analytical (paper)"] + [f"best {m}" for m in (*GANS, BASE)]), rows


COLOURS = {"BiGAN": "C0", "DualGAN": "C1", "GAN": "C2", "LSGAN": "C3", "Base": "k"}
UNITS = {("mico", "ik"): "rad", ("mico", "id"): "N·m", ("fetch", "ik"): "rad, m", ("fetch", "id"): "N·m, N"}


def plot_sizes(T: dict, P: Params, analytical: dict | None = None):
    """RMSE vs data size per method: test (solid) and validation (dashed), the best σ by
    validation at each size for the GANs; the analytical model for the ID (dotted)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for r, robot in enumerate(ROBOTS):
        for c, task in enumerate(TASKS):
            ax = axes[r, c]
            sizes = _sizes(T, robot, task)
            for m in (*GANS, BASE):
                cells = T[robot][task].get(m, {})
                picks = [min((v for k, v in cells.items() if k[0] == s), key=lambda v: v[0]) for s in sizes]
                x = [s * P.data_unit for s in sizes]
                ax.plot(x, [p[1] for p in picks], "-o", color=COLOURS[m], label=m, ms=4)
                ax.plot(x, [p[0] for p in picks], "--", color=COLOURS[m], alpha=0.6)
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
    """Test RMSE (averaged over sizes) against σ for each GAN; the baseline's as a line."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(13, 3.2))
    for ax, (robot, task) in zip(axes, [(r, t) for r in ROBOTS for t in TASKS]):
        for m in GANS:
            curve = sigma_curve(T, robot, task, m)
            ax.plot(list(curve), list(curve.values()), "-o", color=COLOURS[m], label=m, ms=4)
        base = np.mean([v[1] for v in T[robot][task][BASE].values()])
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
