"""Content-addressed data cache under ``data/``.

A generated data set is stored under a key derived from the parameters that produced it:
``data/<namespace>/<key>.npz`` plus ``<key>.json``, a small manifest holding the parameters, the
array shapes and the SHA-256 of the npz file. Files are written atomically (temporary file, then
``os.replace``), arrays are loaded with ``allow_pickle=False``, and an entry whose checksum no
longer matches is deleted and rebuilt.

    cache = Cache()                                    # data/ at the repository root
    arrays = cache.get_or_make("wrist", params, make)  # make() -> dict[str, ndarray]
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
import time
import warnings
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from .paths import data_root

# Bump when a change in generating code must invalidate every cached data set.
CACHE_VERSION = 1


def _plain(obj):
    """JSON-able canonical form of parameters (dataclasses, tuples, numpy scalars, arrays)."""
    if is_dataclass(obj) and not isinstance(obj, type):
        return _plain(asdict(obj))
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float):
        return float(repr(obj)) if np.isfinite(obj) else repr(obj)
    if obj is None or isinstance(obj, (bool, int, str)):
        return obj
    raise TypeError(f"cannot use a {type(obj).__name__} as a cache parameter")


def cache_key(namespace: str, params) -> str:
    """Hex key (16 chars) of ``namespace`` and parameters: equal parameters give equal keys."""
    text = json.dumps({"ns": namespace, "v": CACHE_VERSION, "params": _plain(params)},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class Cache:
    """A folder of content-addressed ``.npz`` data sets with JSON manifests."""

    def __init__(self, root: str | os.PathLike | None = None):
        self.root = Path(root) if root else data_root()

    def paths(self, namespace: str, params) -> tuple[Path, Path]:
        key = cache_key(namespace, params)
        folder = self.root / namespace
        return folder / f"{key}.npz", folder / f"{key}.json"

    def load(self, namespace: str, params) -> dict[str, np.ndarray] | None:
        """The cached arrays, or None when absent or corrupt (a corrupt entry is removed)."""
        npz, manifest = self.paths(namespace, params)
        if not (npz.exists() and manifest.exists()):
            return None
        try:
            expected = json.loads(manifest.read_text())["sha256"]
            if _sha256(npz) != expected:
                raise ValueError("checksum mismatch")
            with np.load(npz, allow_pickle=False) as f:
                return {k: f[k] for k in f.files}
        except Exception as exc:  # corrupt manifest, npz or checksum: rebuild
            warnings.warn(f"cache entry {npz.name} in {namespace!r} is corrupt ({exc}); rebuilding",
                          stacklevel=2)
            npz.unlink(missing_ok=True)
            manifest.unlink(missing_ok=True)
            return None

    def save(self, namespace: str, params, arrays: dict[str, np.ndarray]) -> Path:
        npz, manifest = self.paths(namespace, params)
        arrays = {k: np.asarray(v) for k, v in arrays.items()}
        objects = [k for k, v in arrays.items() if v.dtype.hasobject]
        if objects:
            raise ValueError(f"cannot cache object arrays (they need pickle): {', '.join(objects)}")
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        _atomic_write(npz, buf.getvalue())
        doc = {
            "namespace": namespace,
            "key": npz.stem,
            "cache_version": CACHE_VERSION,
            "params": _plain(params),
            "arrays": {k: list(np.shape(v)) for k, v in arrays.items()},
            "sha256": _sha256(npz),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
        _atomic_write(manifest, (json.dumps(doc, indent=1, sort_keys=True) + "\n").encode())
        return npz

    def get_or_make(self, namespace: str, params,
                    make: Callable[[], dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
        """Load the arrays made with ``params``, or call ``make()``, store and return its arrays."""
        arrays = self.load(namespace, params)
        if arrays is None:
            arrays = make()
            self.save(namespace, params, arrays)
        return arrays

    def dataset(self, namespace: str, params, make):
        """Like :meth:`get_or_make` for a :class:`~studylib.plants.Dataset` (``make() -> Dataset``)."""
        from .plants.base import Dataset

        arrays = self.get_or_make(namespace, params, lambda: make().to_arrays())
        return Dataset.from_arrays(arrays)
