"""Where things live: the repository root, its notebooks, the data cache and the figures.

``STUDYLIB_ROOT`` overrides the root (default: the folder above the installed package, which is
the checkout for the editable install that ``make`` performs); ``STUDYLIB_DATA`` overrides the
data cache (default ``<root>/data``).
"""

from __future__ import annotations

import os
from pathlib import Path


def repo_root() -> Path:
    env = os.environ.get("STUDYLIB_ROOT")
    return Path(env).resolve() if env else Path(__file__).resolve().parents[1]


def notebooks_dir() -> Path:
    return repo_root() / "notebooks"


def figures_root() -> Path:
    return repo_root() / "figures"


def data_root() -> Path:
    env = os.environ.get("STUDYLIB_DATA")
    return Path(env).resolve() if env else repo_root() / "data"
