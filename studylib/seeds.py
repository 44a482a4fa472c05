"""Seeds: one check of a list of seeds, and named child seeds derived from one seed.

A Numerics-floor module (imports nothing of studylib), used by the trainer and the learners and
open to every study and plant.

:func:`check_seeds` is the one validation of a ``seeds=`` argument: an int (one seed) or a
non-empty sequence of non-negative ints (``bool`` is not an int here), returned as a tuple of
Python ints; anything else raises ``ValueError`` naming the first bad value.

:func:`child_seed` / :func:`child_stream` derive an independent stream from a seed and a *name*
(``"trajectories"``, ``("trajectory", "mico", 3)``), instead of arithmetic on the seed
(``1000 * seed + k``, ``seed + 777``) whose streams can collide across studies and sweeps::

    rng = child_stream(P.seed, "validation split")          # a numpy Generator
    s = child_seed(P.seed, "trajectory", robot, k)           # an int, for APIs that take one

How: ``numpy.random.SeedSequence(entropy=seed, spawn_key=words(names))``, where each name
contributes four 32-bit words of the SHA-256 of its text (tagged by type, so ``3`` and ``"3"``
differ). The derivation is stable across processes, machines and Python versions (no ``hash()``,
which is salted per process); ``SeedSequence`` mixes entropy and spawn key so that streams of
different names, or of the same name under different seeds, are statistically independent, and
none equals ``default_rng(seed)``'s own stream. Changing a derivation changes the numbers of
whatever uses it: a study adopting these helpers gets new (equally valid) draws.
"""

from __future__ import annotations

import hashlib
from typing import Sequence

import numpy as np

__all__ = ["check_seeds", "child_seed", "child_sequence", "child_stream"]


def _is_int(x) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


def check_seeds(seeds) -> tuple[int, ...]:
    """``seeds`` as a tuple of ints: one int, or a non-empty sequence of non-negative ints.

    Raises ValueError ("seeds must hold at least one seed", "seeds must be non-negative ints,
    got ...") otherwise."""
    if _is_int(seeds):
        seeds = (seeds,)
    try:
        seeds = tuple(seeds)
    except TypeError:
        raise ValueError(f"seeds must be non-negative ints, got {seeds!r}") from None
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    for s in seeds:
        if not _is_int(s) or s < 0:
            raise ValueError(f"seeds must be non-negative ints, got {s!r}")
    return tuple(int(s) for s in seeds)


def _words(name) -> tuple[int, ...]:
    if _is_int(name):
        text = f"int:{int(name)}"
    elif isinstance(name, str):
        text = f"str:{name}"
    else:
        raise TypeError(f"a child seed's name must be a str or an int, got {type(name).__name__} {name!r}")
    digest = hashlib.sha256(text.encode("utf-8")).digest()
    return tuple(int.from_bytes(digest[i:i + 4], "little") for i in range(0, 16, 4))


def child_sequence(seed: int, *names: str | int) -> np.random.SeedSequence:
    """The ``SeedSequence`` of the stream named ``names`` under ``seed`` (see the module doc)."""
    (seed,) = check_seeds(seed) if _is_int(seed) else (None,)
    if seed is None:
        raise ValueError("seed must be a non-negative int")
    if not names:
        raise ValueError("a child seed needs a name")
    key: tuple[int, ...] = ()
    for name in names:
        key += _words(name)
    return np.random.SeedSequence(entropy=seed, spawn_key=key)


def child_stream(seed: int, *names: str | int) -> np.random.Generator:
    """A numpy ``Generator`` of the stream named ``names`` under ``seed``."""
    return np.random.default_rng(child_sequence(seed, *names))


def child_seed(seed: int, *names: str | int) -> int:
    """An int in [0, 2**63) naming the stream ``names`` under ``seed``, for APIs that take an int
    seed (``torch.manual_seed``, ``default_rng``, a plant's ``seed=``)."""
    lo, hi = child_sequence(seed, *names).generate_state(2, np.uint32)
    return int((int(hi) << 32 | int(lo)) & (2**63 - 1))
