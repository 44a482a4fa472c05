"""studylib.seeds: the one seed-list check (trainer, DeLaN and the MLP share it) and named child
seed streams: deterministic across processes, independent across names and seeds."""

import subprocess
import sys

import numpy as np
import pytest

from studylib import seeds
from studylib.seeds import check_seeds, child_seed, child_sequence, child_stream


@pytest.mark.parametrize("given,expected", [(3, (3,)), (np.int64(2), (2,)), ([0, 5], (0, 5)),
                                            (range(3), (0, 1, 2)), ((np.int32(1),), (1,))])
def test_check_seeds_accepts(given, expected):
    got = check_seeds(given)
    assert got == expected and all(type(s) is int for s in got)


@pytest.mark.parametrize("given,message", [([], "at least one seed"), ((), "at least one seed"),
                                           ([1, -1], "non-negative ints, got -1"),
                                           ([True], "non-negative ints, got True"), (False, "non-negative ints"),
                                           ([1.0], "non-negative ints, got 1.0"), (["1"], "non-negative ints"),
                                           (None, "non-negative ints, got None"), (2.5, "non-negative ints")])
def test_check_seeds_refuses_with_one_message_everywhere(given, message):
    import torch

    from studylib.learners.delan import DeLaNNet
    from studylib.learners.mlp import MLPRegressor, SeedBatchedMLP
    from studylib.trainer import TrainConfig, train

    with pytest.raises(ValueError, match=message):
        check_seeds(given)
    if given is None:
        return  # seeds=None: the learners' and the trainer's "one ordinary seed", not a seed list
    users = [lambda: DeLaNNet(2, (4,), seeds=given), lambda: SeedBatchedMLP(2, (4,), 1, seeds=given),
             lambda: MLPRegressor(hidden=(4,), seeds=given).fit(np.zeros((8, 2)), np.zeros((8, 1))),
             lambda: train(torch.nn.Linear(2, 1), np.zeros((8, 2)), np.zeros((8, 1)), TrainConfig(epochs=1),
                           seeds=given)]
    for make in users:
        with pytest.raises(ValueError, match=message):
            make()


def test_child_streams_are_deterministic_across_processes():
    code = "from studylib.seeds import child_seed; print(child_seed(7, 'trajectory', 'mico', 3))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={"PYTHONHASHSEED": "123", "PATH": ""}).stdout.strip()
    assert int(out) == child_seed(7, "trajectory", "mico", 3)
    assert np.array_equal(child_stream(7, "split").random(5), child_stream(7, "split").random(5))
    assert 0 <= child_seed(7, "x") < 2**63


def test_child_streams_are_distinct_and_independent():
    names = [("a",), ("b",), ("a", "b"), ("b", "a"), ("a", 3), ("a", "3"), (3,), ("ab",)]
    all_seeds = {(s, n): child_seed(s, *n) for s in (0, 1, 2, 1000) for n in names}
    assert len(set(all_seeds.values())) == len(all_seeds), "every (seed, name) its own seed"
    # none is the parent's own stream, nor another seed's
    parent = np.random.default_rng(0).random(4)
    assert not any(np.allclose(child_stream(0, *n).random(4), parent) for n in names)
    # independence: draws of two names are uncorrelated, and means as expected
    x, y = child_stream(0, "x").standard_normal(20_000), child_stream(0, "y").standard_normal(20_000)
    assert abs(np.corrcoef(x, y)[0, 1]) < 0.03 and abs(x.mean()) < 0.03
    z = child_stream(1, "x").standard_normal(20_000)
    assert abs(np.corrcoef(x, z)[0, 1]) < 0.03, "the same name under another seed"


def test_child_stream_is_the_sequence_of_its_name():
    seq = child_sequence(5, "fig", 2)
    assert seq.entropy == 5 and len(seq.spawn_key) == 8
    assert np.array_equal(np.random.default_rng(seq).integers(0, 100, 5), child_stream(5, "fig", 2).integers(0, 100, 5))
    for bad in ((-1, "x"), (True, "x"), (1.5, "x")):
        with pytest.raises(ValueError):
            child_seed(*bad)
    with pytest.raises(ValueError, match="needs a name"):
        child_seed(1)
    with pytest.raises(TypeError, match="str or an int"):
        child_seed(1, 2.5)
    assert seeds.__all__ == ["check_seeds", "child_seed", "child_sequence", "child_stream"]
