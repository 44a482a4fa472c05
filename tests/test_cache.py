import json
import os
import stat
import textwrap
from pathlib import Path

import numpy as np
import pytest

import studylib.cache
from studylib import parallel, trajectories
from studylib.cache import Cache, cache_key, code_digest, source_files
from studylib.plants import Dataset
from studylib.plants.wrist import WristPlant


def _arrays():
    return {"x": np.arange(12.0).reshape(4, 3), "label": np.array(["a", "b", "c", "d"])}


def test_key_depends_on_params_namespace_and_code():
    assert cache_key("ns", {"a": 1, "b": (1.0, 2.0)}) == cache_key("ns", {"b": [1.0, 2.0], "a": 1})
    assert cache_key("ns", {"a": 1}) != cache_key("ns", {"a": 2})
    assert cache_key("ns", {"a": 1}) != cache_key("other", {"a": 1})
    assert cache_key("ns", {"a": 1}, "d1") != cache_key("ns", {"a": 1}, "d2")


def test_round_trip_and_reuse(tmp_path):
    cache = Cache(tmp_path)
    calls = []

    def make():
        calls.append(1)
        return _arrays()

    first = cache.get_or_make("demo", {"n": 4}, make)
    second = cache.get_or_make("demo", {"n": 4}, make)
    assert len(calls) == 1, "second call must come from the cache"
    for k, v in _arrays().items():
        np.testing.assert_array_equal(first[k], v)
        np.testing.assert_array_equal(second[k], v)
    npz, manifest = cache.paths("demo", {"n": 4})
    doc = json.loads(manifest.read_text())
    assert doc["params"] == {"n": 4} and doc["arrays"]["x"] == [4, 3] and len(doc["sha256"]) == 64
    assert doc["code"] == {"sha256": "", "files": []}
    assert not list(npz.parent.glob("*.tmp")), "atomic write leaves no temporary files"


def test_corrupted_entry_is_rebuilt(tmp_path):
    cache = Cache(tmp_path)
    cache.get_or_make("demo", {"n": 4}, _arrays)
    npz, _ = cache.paths("demo", {"n": 4})
    raw = bytearray(npz.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    npz.write_bytes(bytes(raw))
    calls = []

    def make():
        calls.append(1)
        return _arrays()

    with pytest.warns(UserWarning, match="corrupt"):
        out = cache.get_or_make("demo", {"n": 4}, make)
    assert calls == [1]
    np.testing.assert_array_equal(out["x"], _arrays()["x"])
    assert cache.load("demo", {"n": 4}) is not None, "the rebuilt entry is valid again"


def test_no_pickle_objects(tmp_path):
    cache = Cache(tmp_path)
    with pytest.raises(ValueError, match="object arrays"):
        cache.get_or_make("demo", {"n": 1}, lambda: {"obj": np.array([{"a": 1}], dtype=object)})
    assert cache.load("demo", {"n": 1}) is None


def test_dataset_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    ds = Dataset(t=np.arange(5) * 0.1, q=rng.normal(size=(5, 3)), qd=rng.normal(size=(5, 3)),
                 tau=rng.normal(size=(5, 3)), extras={"phase": np.array([0, 1, 0, 1, 0])},
                 meta={"plant": "demo", "dt": 0.001})
    back = Cache(tmp_path).dataset("ds", {"k": 1}, lambda: ds, code=WristPlant)
    again = Cache(tmp_path).dataset("ds", {"k": 1}, lambda: pytest.fail("must be cached"), code=WristPlant)
    _, manifest = Cache(tmp_path).paths("ds", {"k": 1}, WristPlant)
    code = json.loads(manifest.read_text())["code"]
    assert code["sha256"] == code_digest(WristPlant) and "studylib/plants/wrist.py" in code["files"]
    with pytest.raises(ValueError, match="code="):
        Cache(tmp_path).dataset("ds", {"k": 1}, lambda: ds, code=())
    for got in (back, again):
        np.testing.assert_array_equal(got.q, ds.q)
        np.testing.assert_array_equal(got.extras["phase"], ds.extras["phase"])
        assert got.meta == ds.meta
    path = ds.to_json(tmp_path / "log.json")
    from_json = Dataset.from_json(path)
    np.testing.assert_allclose(from_json.tau, ds.tau)
    np.testing.assert_array_equal(from_json.extras["phase"], ds.extras["phase"])


# ---------------------------------------------------------------- keys that follow the code


def test_wrist_digest_covers_its_plant_and_sim_but_no_learner_or_study():
    package = Path(studylib.cache.__file__).parent
    names = {f.relative_to(package).as_posix() for f in source_files((WristPlant, trajectories.gaussian_targets))}
    assert {"plants/wrist.py", "sim.py", "urdf.py", "dataset.py", "trajectories.py"} <= names
    assert not any(n.startswith(("learners", "studies")) or n in ("trainer.py", "cache.py", "plants/__init__.py")
                   for n in names), names
    # a module, its dotted name and a class defined in it name the same code
    assert code_digest(WristPlant) == code_digest("studylib.plants.wrist") == code_digest(
        __import__("studylib.plants.wrist", fromlist=["x"]))
    with pytest.raises(ValueError, match="not part of"):
        code_digest(json)


def _fake_package(root):
    """fakelib: two plants importing a shared sim (one also its urdf, inside a function), a
    learner, and a plants/__init__ importing both plants."""
    files = {
        "__init__.py": "",
        "sim.py": "from .urdf import build\nSTEP = 1e-3\n",
        "urdf.py": "def build():\n    return '<robot/>'\n",
        "learner.py": "from . import sim\nLR = 1e-3\n",
        "plants/__init__.py": "from .a import A\nfrom .b import B\n",
        "plants/a.py": "from ..sim import STEP\nclass A:\n    gain = 1.0\n",
        "plants/b.py": textwrap.dedent("""\
            import fakelib.sim
            class B:
                def make(self):
                    from .. import urdf
                    return urdf.build()
            """),
    }
    pkg = root / "fakelib"
    for name, text in files.items():
        (pkg / name).parent.mkdir(parents=True, exist_ok=True)
        (pkg / name).write_text(text)
    return pkg


def _edit(path, line="# edited\n"):
    path.write_text(path.read_text() + line)


def test_editing_one_plant_changes_its_keys_only(tmp_path):
    pkg = _fake_package(tmp_path)
    digest = lambda m: code_digest(f"fakelib.{m}", root=pkg)  # noqa: E731
    names = lambda m: [f.relative_to(pkg).as_posix() for f in source_files(f"fakelib.{m}", root=pkg)]  # noqa: E731
    assert names("plants.a") == ["plants/a.py", "sim.py", "urdf.py"]
    assert names("plants.b") == ["plants/b.py", "sim.py", "urdf.py"]
    before = {m: digest(m) for m in ("plants.a", "plants.b")}
    assert before["plants.a"] != before["plants.b"]

    _edit(pkg / "plants" / "a.py")
    after_a = {m: digest(m) for m in before}
    assert after_a["plants.a"] != before["plants.a"], "editing plant a must change a's key"
    assert after_a["plants.b"] == before["plants.b"], "editing plant a must not change b's key"

    for untouched in ("learner.py", "plants/__init__.py"):
        _edit(pkg / untouched)
        assert {m: digest(m) for m in before} == after_a, f"editing {untouched} must change no plant's key"

    _edit(pkg / "urdf.py")  # shared by both through sim (a) and a function-level import (b)
    after_urdf = {m: digest(m) for m in before}
    assert all(after_urdf[m] != after_a[m] for m in before)


def test_cache_rebuilds_only_the_edited_plants_data(tmp_path, monkeypatch):
    pkg = _fake_package(tmp_path / "src")
    monkeypatch.setattr(studylib.cache, "_PACKAGE_DIR", pkg)
    cache = Cache(tmp_path / "data")
    made = []

    def get(plant):
        def make():
            made.append(plant)
            return {"x": np.arange(3.0)}
        return cache.get_or_make(plant, {"n": 3}, make, code=f"fakelib.plants.{plant}")

    get("a"), get("b")
    assert made == ["a", "b"]
    get("a"), get("b")
    assert made == ["a", "b"], "unchanged code: both come from the cache"
    _edit(pkg / "learner.py")
    get("a"), get("b")
    assert made == ["a", "b"], "a learner edit rebuilds nothing"
    _edit(pkg / "plants" / "b.py")
    get("a"), get("b")
    assert made == ["a", "b", "b"], "a plant edit rebuilds that plant's data only"
    doc = json.loads(cache.paths("b", {"n": 3}, "fakelib.plants.b")[1].read_text())
    assert doc["code"]["files"] == ["fakelib/plants/b.py", "fakelib/sim.py", "fakelib/urdf.py"]


# ---------------------------------------------------------------- data keys follow what generates them

PLANTS = ("plants.wrist", "plants.arms", "plants.arm2r", "plants.fin", "plants.flexure")
# what studies 01 and 05 key their flexure runs and GAN cells on (lnn_flexure._plant_code, gan_ik_id.CELL_CODE)
STUDY_CODE = {"01 runs": ("plants.flexure", "signals", "trajectories"),
              "05 cells": ("learners.mlp", "learners.gan", "trainer", "metrics")}


def _package_copy(tmp_path):
    import shutil

    src = Path(studylib.cache.__file__).parent
    dst = tmp_path / "studylib"
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
    return dst


def _keys(pkg):
    keys = {m: code_digest(f"studylib.{m}", root=pkg) for m in PLANTS}
    keys.update({name: code_digest(tuple(f"studylib.{m}" for m in mods), root=pkg)
                 for name, mods in STUDY_CODE.items()})
    return keys


def test_executor_and_progress_bars_are_in_no_data_key(tmp_path):
    pkg = _package_copy(tmp_path)
    for m in PLANTS:
        names = {f.relative_to(pkg).as_posix() for f in source_files(f"studylib.{m}", root=pkg)}
        assert "sim.py" in names and f"{m.replace('.', '/')}.py" in names
        assert not names & {"parallel.py", "progress.py", "cache.py"}, (m, names)
    before = _keys(pkg)
    assert len(set(before.values())) == len(before)
    for name in ("parallel.py", "progress.py"):
        _edit(pkg / name, "\nEDITED = True\n")
    assert _keys(pkg) == before, "an edit to the executor or the progress bars must keep every data key"
    # named explicitly, progress is covered like any module
    assert code_digest("studylib.progress", root=pkg) != ""

    _edit(pkg / "plants" / "wrist.py")
    after_plant = _keys(pkg)
    assert [k for k in before if after_plant[k] != before[k]] == ["plants.wrist"]

    _edit(pkg / "sim.py")
    after_sim = _keys(pkg)
    assert all(after_sim[m] != after_plant[m] for m in PLANTS), "every plant runs the simulator"
    assert after_sim["05 cells"] == before["05 cells"], "GAN cells do not run the simulator"


# ---------------------------------------------------------------- a cache that checks what it returns


def test_an_entry_of_other_parameters_under_a_key_is_not_returned(tmp_path):
    import shutil

    cache = Cache(tmp_path)
    cache.save("demo", {"n": 1}, {"x": np.ones(3)})
    src_npz, src_json = cache.paths("demo", {"n": 1})
    dst_npz, dst_json = cache.paths("demo", {"n": 2})
    shutil.copy(src_npz, dst_npz)  # another entry, its checksum intact, placed under n=2's key
    shutil.copy(src_json, dst_json)
    with pytest.warns(UserWarning, match="other key, params"):
        assert cache.load("demo", {"n": 2}) is None
    assert not dst_npz.exists() and not dst_json.exists(), "the misplaced entry is removed"
    np.testing.assert_array_equal(cache.load("demo", {"n": 1})["x"], np.ones(3)), "the right one stays"

    # the right key but a manifest edited to other parameters, namespace or code digest
    for field, value in (("params", {"n": 9}), ("namespace", "other"), ("code", {"sha256": "0" * 64, "files": []})):
        cache.save("demo", {"n": 1}, {"x": np.ones(3)})
        doc = json.loads(src_json.read_text())
        doc[field] = value
        src_json.write_text(json.dumps(doc))
        with pytest.warns(UserWarning, match=f"other {field}"):
            assert cache.load("demo", {"n": 1}) is None
    made = cache.get_or_make("demo", {"n": 1}, lambda: {"x": np.zeros(2)})
    np.testing.assert_array_equal(made["x"], np.zeros(2))


def test_manifest_parameters_of_every_kind_match_after_the_round_trip(tmp_path):
    cache = Cache(tmp_path)
    params = {"f": 0.1, "big": 1e300, "nan": float("nan"), "inf": -np.inf, "t": (1, 2.5), "arr": np.arange(3.0),
              "np": np.float32(0.25), "none": None, "b": True, "nested": {"k": [1, {"z": "s"}]}}
    cache.save("demo", params, {"x": np.ones(1)})
    assert cache.load("demo", params) is not None


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077])
def test_cache_files_respect_the_umask(tmp_path, umask):
    previous = os.umask(umask)
    try:
        cache = Cache(tmp_path / "data")
        cache.save("demo", {"n": 1}, {"x": np.ones(3)})
        npz, manifest = cache.paths("demo", {"n": 1})
        assert studylib.cache._umask() == umask
    finally:
        os.umask(previous)
    for path in (npz, manifest):
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask, path.name
    assert stat.S_IMODE(npz.parent.stat().st_mode) == 0o777 & ~umask


# ---------------------------------------------------------------- the cached map (sweeps)

CALLS: list = []


def _cell(item):
    """A sweep cell: fails on the item marked 'boom' (an interruption), else squares."""
    CALLS.append(item["x"])
    if item.get("boom"):
        raise KeyboardInterrupt
    return {"y": np.array([item["x"] ** 2, 0.5]), "label": np.array("x%d" % item["x"])}


def test_cached_map_resumes_after_an_interruption_computing_only_missing_cells(tmp_path):
    cache = Cache(tmp_path)
    items = [{"x": x} for x in range(6)]
    keys = [{"x": x} for x in range(6)]
    CALLS.clear()
    broken = [dict(it, boom=it["x"] == 3) for it in items]
    with pytest.raises(KeyboardInterrupt):
        cache.map("sweep", keys, _cell, broken, code=trajectories, jobs=1)
    assert CALLS == [0, 1, 2, 3]
    CALLS.clear()
    got = cache.map("sweep", keys, _cell, items, code=trajectories, jobs=1)
    assert CALLS == [3, 4, 5], "only the cells not stored before the interruption"
    assert [float(r["y"][0]) for r in got] == [0, 1, 4, 9, 16, 25] and str(got[5]["label"]) == "x5"
    CALLS.clear()
    again = cache.map("sweep", keys, _cell, items, code=trajectories, jobs=1, desc="cells")
    assert CALLS == [], "a complete sweep computes nothing"
    for a, b in zip(got, again):
        assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) and a[k].dtype == b[k].dtype for k in a)
    # the code is part of every key: other code, every cell again
    CALLS.clear()
    cache.map("sweep", keys, _cell, items, code=WristPlant, jobs=1)
    assert CALLS == [0, 1, 2, 3, 4, 5]


def test_cached_map_computes_equal_keys_once_and_converts_results(tmp_path):
    cache = Cache(tmp_path)
    CALLS.clear()
    items = [{"x": x} for x in (2, 7, 2, 7, 2)]
    encode = lambda r: {"y": r["y"]}  # noqa: E731
    decode = lambda a: float(a["y"][0])  # noqa: E731
    got = cache.map(["a", "b", "a", "b", "c"], items, _cell, items, jobs=1, encode=encode, decode=decode)
    assert got == [4.0, 49.0, 4.0, 49.0, 4.0]
    assert sorted(CALLS) == [2, 2, 7], "one computation per (namespace, key)"
    with pytest.raises(ValueError, match="2 keys for 3 items"):
        cache.map("a", items[:2], _cell, items[:3], jobs=1)


def _slow_cell(item):
    import time

    time.sleep(0.05 * (3 - item % 3))  # finishes out of order
    return {"y": np.array(float(item))}


def test_cached_map_on_a_local_cluster_stores_each_cell_and_keeps_the_order(tmp_path, monkeypatch):
    monkeypatch.delenv(parallel.ENV_SCHEDULER, raising=False)
    cache = Cache(tmp_path)
    got = cache.map("par", [{"i": i} for i in range(6)], _slow_cell, list(range(6)), jobs=2)
    assert [float(r["y"]) for r in got] == [0, 1, 2, 3, 4, 5]
    assert len(list((tmp_path / "par").glob("*.npz"))) == 6
    back = cache.map("par", [{"i": i} for i in range(6)], pytest.fail, list(range(6)), jobs=2)
    assert [float(r["y"]) for r in back] == [0, 1, 2, 3, 4, 5]


# ---------------------------------------------------------------- array digests


def test_array_digest_keeps_dtype_and_shape_not_layout():
    from studylib.cache import array_digest

    a = np.arange(6.0).reshape(2, 3)
    assert array_digest(a) == array_digest(a.copy()) == array_digest(np.asfortranarray(a))
    assert array_digest(a) == array_digest(a.astype(">f8")), "byte order is not content"
    assert array_digest(a) != array_digest(a.astype(np.float32)), "dtype is content"
    assert array_digest(a) != array_digest(a.ravel()), "shape is content"
    assert array_digest(np.arange(3)) != array_digest(np.arange(3.0))
    assert array_digest({"x": a, "y": a[0]}) == array_digest({"y": a[0], "x": a})
    assert array_digest({"x": a, "y": a[0]}) != array_digest({"x": a[0], "y": a})
    assert array_digest([a, a[0]]) != array_digest([a[0], a])
    assert array_digest({"0": a}) != array_digest([a]) != array_digest(a)
    assert len(array_digest(a)) == 64
    with pytest.raises(ValueError, match="object"):
        array_digest({"o": np.array([{}], dtype=object)})


def test_a_packages_lazy_imports_of_its_members_are_not_followed(tmp_path):
    from studylib.cache import imported_source_files

    pkg = tmp_path / "fakelib"
    files = {"__init__.py": "", "base.py": "X = 1\n",
             "reg/__init__.py": "from ..base import X\nclass Entry:\n    pass\n"
                                "def registry():\n    from . import one, two\n    return [one, two]\n",
             "reg/one.py": "from . import Entry\n", "reg/two.py": "from . import Entry\nimport fakelib.base\n"}
    for name, text in files.items():
        (pkg / name).parent.mkdir(parents=True, exist_ok=True)
        (pkg / name).write_text(text)
    names = lambda fs: [f.relative_to(pkg).as_posix() for f in fs]  # noqa: E731
    assert names(source_files("fakelib.reg.one", root=pkg)) == ["base.py", "reg/__init__.py", "reg/one.py"]
    assert names(imported_source_files("import fakelib.reg.two\nimport numpy\n", root=pkg)) == [
        "base.py", "reg/__init__.py", "reg/two.py"]
    with pytest.raises(SyntaxError):
        imported_source_files("x = = 1", root=pkg)
