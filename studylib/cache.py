"""Content-addressed data cache under ``data/``.

A generated data set is stored under a key derived from the parameters that produced it and from
the source code that generates it: ``data/<namespace>/<key>.npz`` plus ``<key>.json``, a small
manifest holding the parameters, the code digest and the files it covers, the array shapes and
the SHA-256 of the npz file. Files are written atomically (temporary file, then ``os.replace``)
with the permissions the umask gives any new file (so workers running as other users of a group
can reuse them), and arrays are loaded with ``allow_pickle=False``. An entry is used only when its
npz matches the manifest's checksum and the manifest names the namespace, key, parameters and
code digest asked for; any other entry at that place is corrupt: it is deleted and rebuilt.

    cache = Cache()                                         # data/ at the repository root
    ds = cache.dataset("wrist", params, make, code=WristPlant)   # make() -> Dataset
    arrays = cache.get_or_make("demo", params, make, code=studylib.trajectories)
    scores = cache.map("sweep", keys, train_one, items, code=CELL_CODE)   # a cached sweep

:meth:`Cache.map` is the sweep's cache: it loads the cells already stored, runs the missing ones
on the executor (:mod:`studylib.parallel`), stores each as it finishes and returns all of them in
input order, so an interrupted sweep resumes where it stopped. :func:`array_digest` names arrays
by their content (dtype, shape and bytes), for keys that follow data whatever produced them.

``code`` names what generates the data: modules, classes or functions of studylib (or dotted
module names). Its digest (:func:`code_digest`) covers their module files and every studylib
module those import, followed transitively through ``import`` statements read with :mod:`ast`
(nothing is imported to compute it). A plant's data thus follow its own module, the simulator,
the URDF builder and whatever else it imports, and nothing else: editing one plant rebuilds that
plant's data only, editing a learner or a study rebuilds nothing. Parent packages'
``__init__.py`` files are not followed implicitly (``plants/__init__.py`` imports every plant),
and a package's ``__init__.py`` that is imported does not bring in the members it imports only
inside its functions (the studies' registry, a lazy module ``__getattr__``).

Modules that take part in generating data without deciding any of its values are left out of
every key, and are not followed further: exactly the files named in :data:`NOT_GENERATING`
(paths inside the package), today only ``progress.py``, the progress bars the plants and the
trainer draw (a bar yields what it wraps, unchanged; its docstring keeps that promise). So an
edit to the bars, or to the executor (``parallel.py``, which no generating module imports), keeps
every data set. A module named there explicitly in ``code=`` is still covered. Anything else
stays in: add to the list only a module whose edits cannot change a single stored value.
"""

from __future__ import annotations

import ast
import contextlib
import hashlib
import io
import json
import os
import sys
import tempfile
import time
import types
import warnings
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import parallel
from .dataset import Dataset
from .paths import data_root

_PACKAGE_DIR = Path(__file__).resolve().parent  # studylib/; files are named relative to its parent

# Package-internal files (relative to the package folder) that generate no data: left out of every
# code digest when reached through an import (see the module docstring). Keep it narrow.
NOT_GENERATING = frozenset({"progress.py"})


# -- the code digest ----------------------------------------------------------------------------
def _module_file(dotted: str, root: Path) -> Path | None:
    """The source file of package-internal module ``dotted`` under ``root``, or None."""
    parts = dotted.split(".")
    if parts[0] != root.name:
        return None
    base = root.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _module_name(path: Path, root: Path) -> str:
    rel = path.relative_to(root.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


_IMPORTS: dict[tuple[str, str, bytes], frozenset[Path]] = {}  # (file, root, its SHA-256) -> its imports


def _imported_files(path: Path, root: Path) -> set[Path]:
    """Package-internal module files that ``path`` imports (anywhere in it, functions included);
    remembered per file content, so a file is parsed once while it is unchanged."""
    data = path.read_bytes()
    memo = (str(path), str(root), hashlib.sha256(data).digest())
    if memo not in _IMPORTS:
        _IMPORTS[memo] = frozenset(_parse_imports(path, root, data))
    return set(_IMPORTS[memo])


def _parse_imports(path: Path, root: Path, data: bytes) -> set[Path]:
    name = _module_name(path, root)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    tree = ast.parse(data, filename=str(path))
    if path.name != "__init__.py":
        return _imports_in(tree, package, root)
    # a package's lazy imports of its own members (a registry such as studies._registry, a
    # module __getattr__) are not its dependencies: a member counts where it is imported itself
    lazy: set[Path] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            lazy |= {f for f in _imports_in(node, package, root) if path.parent in f.parents}
    top = [n for n in tree.body if not isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]
    eager = _imports_in(ast.Module(body=top, type_ignores=[]), package, root)
    return (_imports_in(tree, package, root) - lazy) | eager


def _imports_in(tree: ast.AST, package: str, root: Path) -> set[Path]:
    """Package-internal module files that the statements of ``tree`` import (relative imports
    resolved against ``package``)."""
    found: set[Path] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                f = _module_file(alias.name, root)
                if f is not None:
                    found.add(f)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - (node.level - 1)] + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                sub = _module_file(f"{base}.{alias.name}", root)  # "from pkg import module"
                f = sub if sub is not None else _module_file(base, root)
                if f is not None:
                    found.add(f)
    return found


def _start_file(obj, root: Path) -> Path:
    """The module file of a code object given to ``code=``: module, class, function, name or path."""
    if isinstance(obj, str) and obj.split(".")[0] == root.name and "/" not in obj and not obj.endswith(".py"):
        path = _module_file(obj, root)  # a dotted module name: "studylib.plants.wrist"
    elif isinstance(obj, (str, os.PathLike)):
        path = Path(obj).resolve()
    else:
        module = obj if isinstance(obj, types.ModuleType) else sys.modules.get(getattr(obj, "__module__", ""))
        path = Path(module.__file__).resolve() if getattr(module, "__file__", None) else None
    if path is None or not path.is_file():
        raise ValueError(f"code={obj!r}: not a module, class or function with a source file under {root}")
    try:
        path.relative_to(root)
    except ValueError:
        raise ValueError(f"code={obj!r}: {path} is not part of {root.name} ({root})") from None
    return path


def _as_tuple(code) -> tuple:
    if code is None:
        return ()
    return tuple(code) if isinstance(code, (tuple, list, set, frozenset)) else (code,)


def source_files(code, root: Path | None = None, skip=NOT_GENERATING) -> list[Path]:
    """The module files of ``code`` and every package-internal module they import, transitively.

    ``root``: the package folder (default: studylib's own); only modules under it are followed.
    ``skip``: files (relative to ``root``) left out, and not followed, when reached through an
    import (default :data:`NOT_GENERATING`; ``skip=()`` follows everything).
    """
    root = Path(root) if root else _PACKAGE_DIR
    return _follow([_start_file(obj, root) for obj in _as_tuple(code)], root, skip)


def imported_source_files(source: str, root: Path | None = None, skip=NOT_GENERATING) -> list[Path]:
    """The package modules that Python ``source`` (a script, a notebook's code) imports, and
    every package-internal module they import, transitively: :func:`source_files` started from
    the import statements of ``source`` (absolute imports; read with :mod:`ast`, not run).
    Raises SyntaxError when ``source`` does not parse."""
    root = Path(root) if root else _PACKAGE_DIR
    start = _imports_in(ast.parse(source), "", root)
    return _follow(sorted(f for f in start if f.relative_to(root).as_posix() not in skip), root, skip)


def _follow(todo: list[Path], root: Path, skip) -> list[Path]:
    seen: set[Path] = set()
    todo = list(todo)
    while todo:
        path = todo.pop()
        if path not in seen:
            seen.add(path)
            todo.extend(f for f in _imported_files(path, root) - seen
                        if f.relative_to(root).as_posix() not in skip)
    return sorted(seen)


def _names(files: list[Path], root: Path) -> list[str]:
    return [f.relative_to(root.parent).as_posix() for f in files]


def code_digest(code, root: Path | None = None, skip=NOT_GENERATING) -> str:
    """SHA-256 hex digest of the names and bytes of the :func:`source_files` of ``code``.

    Files are named relative to the package's parent (``studylib/sim.py``), so the digest does
    not depend on where the checkout lives. ``code=()`` gives ``""`` (no code).
    """
    root = Path(root) if root else _PACKAGE_DIR
    return files_digest(source_files(code, root, skip), root)


def files_digest(files: Sequence[Path], root: Path | None = None) -> str:
    """SHA-256 hex digest of package files' names (relative to the package's parent) and bytes,
    as :func:`code_digest` takes it; ``""`` for no files."""
    root = Path(root) if root else _PACKAGE_DIR
    files = sorted(files)
    if not files:
        return ""
    h = hashlib.sha256()
    for name, path in zip(_names(files, root), files):
        h.update(name.encode() + b"\0" + hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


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


def cache_key(namespace: str, params, code_digest: str = "") -> str:
    """Hex key (16 chars) of ``namespace``, parameters and the generating code's digest:
    equal parameters and equal code give equal keys."""
    text = json.dumps({"ns": namespace, "code": code_digest, "params": _plain(params)},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def array_digest(arrays) -> str:
    """SHA-256 hex digest of arrays' content: for each array its dtype, shape and bytes.

    ``arrays``: a mapping of names to arrays (names are part of the digest, order is not), a
    sequence of arrays (order is), or one array; anything ``np.asarray`` takes. Equal values of
    another dtype (float32 vs float64, int vs float) or shape ((6,) vs (2, 3)) give another
    digest; the memory layout (C or Fortran order, a view or a copy) and the byte order do not.
    Object arrays are refused (their bytes are pointers).
    """
    if isinstance(arrays, Mapping):
        named = [(str(k), arrays[k]) for k in sorted(arrays, key=str)]
        h = hashlib.sha256(b"mapping")
    elif isinstance(arrays, (list, tuple)):
        named = [(str(i), a) for i, a in enumerate(arrays)]
        h = hashlib.sha256(b"sequence")
    else:
        named = [("", arrays)]
        h = hashlib.sha256(b"array")
    for name, value in named:
        a = np.asarray(value)
        if a.dtype.hasobject:
            raise ValueError(f"array_digest: {name or 'the array'} is an object array")
        if a.dtype.byteorder == ">":
            a = a.astype(a.dtype.newbyteorder("<"))
        a = np.ascontiguousarray(a)
        h.update(json.dumps([name, a.dtype.str, list(a.shape)]).encode() + b"\0" + a.tobytes())
    return h.hexdigest()


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _umask() -> int:
    """The process's umask, read without changing it where the OS allows (Linux), else by the
    set-and-restore idiom."""
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically, as readable as the umask makes a new file (mkstemp
    alone would make it its owner's only)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        if hasattr(os, "fchmod"):
            os.fchmod(fd, 0o666 & ~_umask())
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

    def paths(self, namespace: str, params, code=()) -> tuple[Path, Path]:
        """(npz, manifest) of the entry for ``params`` made by ``code`` (see the module doc)."""
        return self._paths(namespace, params, code_digest(code))

    def _paths(self, namespace: str, params, digest: str) -> tuple[Path, Path]:
        key = cache_key(namespace, params, digest)
        folder = self.root / namespace
        return folder / f"{key}.npz", folder / f"{key}.json"

    def load(self, namespace: str, params, code=()) -> dict[str, np.ndarray] | None:
        """The cached arrays, or None when absent or corrupt (a corrupt entry is removed): a
        checksum that does not match, or a manifest naming another namespace, key, parameters or
        code digest than the ones asked for."""
        return self._load(namespace, params, code_digest(code))

    def _load(self, namespace: str, params, digest: str) -> dict[str, np.ndarray] | None:
        npz, manifest = self._paths(namespace, params, digest)
        if not (npz.exists() and manifest.exists()):
            return None
        try:
            doc = json.loads(manifest.read_text())
            asked = {"namespace": namespace, "key": npz.stem, "params": _plain(params), "code": digest}
            found = {"namespace": doc.get("namespace"), "key": doc.get("key"), "params": doc.get("params"),
                     "code": (doc.get("code") or {}).get("sha256")}
            wrong = [k for k in asked if found[k] != asked[k]]
            if wrong:
                raise ValueError(f"its manifest names other {', '.join(wrong)} than asked for")
            if _sha256(npz) != doc["sha256"]:
                raise ValueError("checksum mismatch")
            with np.load(npz, allow_pickle=False) as f:
                return {k: f[k] for k in f.files}
        except Exception as exc:  # corrupt manifest, npz or checksum, or another entry's: rebuild
            warnings.warn(f"cache entry {npz.name} in {namespace!r} is corrupt ({exc}); rebuilding",
                          stacklevel=3)
            npz.unlink(missing_ok=True)
            manifest.unlink(missing_ok=True)
            return None

    def save(self, namespace: str, params, arrays: dict[str, np.ndarray], code=()) -> Path:
        return self._save(namespace, params, arrays, code_digest(code), _names(source_files(code), _PACKAGE_DIR))

    def _save(self, namespace: str, params, arrays: dict[str, np.ndarray], digest: str, files: list[str]) -> Path:
        npz, manifest = self._paths(namespace, params, digest)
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
            "params": _plain(params),
            "code": {"sha256": digest, "files": files},
            "arrays": {k: list(np.shape(v)) for k, v in arrays.items()},
            "sha256": _sha256(npz),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
        _atomic_write(manifest, (json.dumps(doc, indent=1, sort_keys=True) + "\n").encode())
        return npz

    def get_or_make(self, namespace: str, params, make: Callable[[], dict[str, np.ndarray]],
                    code=()) -> dict[str, np.ndarray]:
        """Load the arrays made with ``params`` by ``code``, or call ``make()``, store and return
        its arrays. ``code=()`` keys by the parameters alone (the entry never follows the code)."""
        arrays = self.load(namespace, params, code)
        if arrays is None:
            arrays = make()
            self.save(namespace, params, arrays, code)
        return arrays

    def map(self, namespace: str | Sequence[str], keys: Sequence, fn: Callable, items: Sequence,
            code=(), *, jobs: int | None = None, scheduler: str | None = None, limit: int | None = None,
            desc: str | None = None, encode: Callable[[Any], dict] | None = None,
            decode: Callable[[dict], Any] | None = None) -> list:
        """``[fn(item) for item in items]`` through the cache: the stored results are loaded, the
        missing ones computed on the executor, each stored as it finishes; all in input order.

        ``keys[i]`` are the parameters that identify ``items[i]``'s result (as ``params`` of
        :meth:`get_or_make`), under ``namespace`` (one for all, or one per item) and ``code``
        (what computes it, digested once for the call). Items of equal namespace and key are
        computed once. An interrupted call (an error, Ctrl-C) keeps what had finished: the next
        call computes only what is still missing, none twice.

        ``jobs``, ``scheduler``: as :func:`studylib.parallel.executor` (default
        ``STUDYLIB_SCHEDULER``, else a local cluster of ``STUDYLIB_JOBS`` or all cores; with one
        item to compute and no ``jobs`` given, it runs here). ``limit``: tasks in flight (default
        twice the workers). ``desc``: a progress bar, labelled ``"{desc}: M of N"``.
        ``encode(result) -> {name: array}`` and ``decode(arrays) -> result`` convert results for
        storage (default: results are already such dicts); every result returned, computed now
        or loaded, has been through ``decode(encode(...))``, so a resumed run returns exactly what
        a fresh one does.
        """
        keys, items = list(keys), list(items)
        if len(keys) != len(items):
            raise ValueError(f"Cache.map: {len(keys)} keys for {len(items)} items")
        spaces = [namespace] * len(keys) if isinstance(namespace, str) else list(namespace)
        if len(spaces) != len(keys):
            raise ValueError(f"Cache.map: {len(spaces)} namespaces for {len(items)} items")
        encode = encode or (lambda result: result)
        decode = decode or dict
        digest, files = code_digest(code), _names(source_files(code), _PACKAGE_DIR)
        where: dict[str, list[int]] = {}  # each distinct entry -> the indices it answers
        for i, (ns, key) in enumerate(zip(spaces, keys)):
            where.setdefault(cache_key(ns, key, digest), []).append(i)
        results: list = [None] * len(items)
        first = []  # the first index of each entry still to compute
        for indices in where.values():
            i = indices[0]
            hit = self._load(spaces[i], keys[i], digest)
            if hit is None:
                first.append(i)
            else:
                for k in indices:
                    results[k] = decode(hit)
        if not first:
            return results
        ids = {i: id_ for id_, indices in where.items() for i in indices[:1]}

        def done(j, result):
            i = first[j]
            arrays = encode(result)
            self._save(spaces[i], keys[i], arrays, digest, files)
            for k in where[ids[i]]:
                results[k] = decode({name: np.asarray(v) for name, v in arrays.items()})

        if jobs is None and len(first) == 1:
            jobs = 1
        with parallel.executor(jobs, scheduler) as ex:
            ex.map(fn, [items[i] for i in first], limit=limit or 2 * ex.jobs, on_done=done,
                   desc=f"{desc}: {len(first)} of {len(items)}" if desc else None)
        return results

    def dataset(self, namespace: str, params, make: Callable[[], Dataset], *, code) -> Dataset:
        """Like :meth:`get_or_make` for a :class:`~studylib.dataset.Dataset` (``make() -> Dataset``).

        ``code`` is required: the plant (its class or module) and anything else of studylib that
        ``make`` runs to generate the data, e.g. ``code=(WristPlant, trajectories.gaussian_targets)``.
        """
        if not _as_tuple(code):
            raise ValueError("Cache.dataset needs code=: the plant (and helpers) that make the data")
        arrays = self.get_or_make(namespace, params, lambda: make().to_arrays(), code)
        return Dataset.from_arrays(arrays)
