"""Progress bars: widgets in JupyterLab, text on the command line.

``studylib run`` starts notebooks in its own kernelspec, whose environment sets
``STUDYLIB_PROGRESS=text``: there the bars are plain text on stderr, which papermill echoes to the
terminal (updated at most every few seconds). Anywhere else ``tqdm.auto`` picks the best form.

Inside a task on a Dask worker (:mod:`studylib.parallel`) bars are off: a worker's stderr is the
terminal that started the cluster (or the worker's own log), not the notebook's run.log, and the
notebook already shows a bar of finished tasks.
"""

from __future__ import annotations

import os
from functools import partial


def _choose():
    if os.environ.get("STUDYLIB_PROGRESS") == "text":
        from tqdm.std import tqdm as text_tqdm

        return partial(text_tqdm, mininterval=5.0, ascii=True)
    from tqdm.auto import tqdm as auto_tqdm

    return auto_tqdm


def _on_worker() -> bool:
    from . import parallel

    return bool(getattr(parallel._task, "on_worker", False))


def tqdm(*args, **kwargs):
    """``tqdm.auto.tqdm`` with the same arguments (text form under ``studylib run``; disabled in a
    task on a Dask worker)."""
    if _on_worker():
        kwargs["disable"] = True
    return _choose()(*args, **kwargs)
