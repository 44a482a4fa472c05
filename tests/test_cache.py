import json

import numpy as np
import pytest

from studylib.cache import Cache, cache_key
from studylib.plants import Dataset


def _arrays():
    return {"x": np.arange(12.0).reshape(4, 3), "label": np.array(["a", "b", "c", "d"])}


def test_key_depends_on_params_only():
    assert cache_key("ns", {"a": 1, "b": (1.0, 2.0)}) == cache_key("ns", {"b": [1.0, 2.0], "a": 1})
    assert cache_key("ns", {"a": 1}) != cache_key("ns", {"a": 2})
    assert cache_key("ns", {"a": 1}) != cache_key("other", {"a": 1})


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
    back = Cache(tmp_path).dataset("ds", {"k": 1}, lambda: ds)
    again = Cache(tmp_path).dataset("ds", {"k": 1}, lambda: pytest.fail("must be cached"))
    for got in (back, again):
        np.testing.assert_array_equal(got.q, ds.q)
        np.testing.assert_array_equal(got.extras["phase"], ds.extras["phase"])
        assert got.meta == ds.meta
    path = ds.to_json(tmp_path / "log.json")
    from_json = Dataset.from_json(path)
    np.testing.assert_allclose(from_json.tau, ds.tau)
    np.testing.assert_array_equal(from_json.extras["phase"], ds.extras["phase"])
