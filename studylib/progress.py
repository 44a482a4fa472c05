"""Progress bars: widgets in JupyterLab, text on the command line.

``studylib run`` starts notebooks in its own kernelspec, whose environment sets
``STUDYLIB_PROGRESS=text``: there the bars are plain text on stderr, which papermill echoes to the
terminal (updated at most every few seconds). Anywhere else ``tqdm.auto`` picks the best form.

Inside a task on a Dask worker bars are off: a worker's stderr is the terminal that started the
cluster (or the worker's own log), not the notebook's run.log, and the notebook already shows a
bar of finished tasks. The executor says so: :mod:`studylib.parallel` runs a worker's task inside
:func:`silenced`. This module imports nothing of studylib (the executor tells it, not the other
way round).

A bar never changes what it wraps (``tqdm(iterable)`` yields the same items in the same order),
so this module generates no data: the data cache leaves it out of every data key
(``studylib.cache.NOT_GENERATING``). Keep it that way.
"""

from __future__ import annotations

import contextlib
import os
import threading
from functools import partial
from typing import Iterator

_state = threading.local()  # .silent: bars off in this thread (set by silenced())


def _choose():
    if os.environ.get("STUDYLIB_PROGRESS") == "text":
        from tqdm.std import tqdm as text_tqdm

        return partial(text_tqdm, mininterval=5.0, ascii=True)
    from tqdm.auto import tqdm as auto_tqdm

    return auto_tqdm


@contextlib.contextmanager
def silenced(when: bool = True) -> Iterator[None]:
    """Bars created in this thread within the block are disabled (when ``when``; a block nested
    in a silenced one stays silenced)."""
    previous = getattr(_state, "silent", False)
    _state.silent = previous or bool(when)
    try:
        yield
    finally:
        _state.silent = previous


def is_silenced() -> bool:
    """True inside :func:`silenced` (in this thread)."""
    return bool(getattr(_state, "silent", False))


def tqdm(*args, **kwargs):
    """``tqdm.auto.tqdm`` with the same arguments (text form under ``studylib run``; disabled
    within :func:`silenced`, i.e. in a task on a Dask worker)."""
    if is_silenced():
        kwargs["disable"] = True
    return _choose()(*args, **kwargs)
