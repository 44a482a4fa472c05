"""Where a benchmark's numbers come from: the commit it ran at and when (UTC), for its results file."""

from __future__ import annotations

import datetime as dt
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def commit_and_time() -> tuple[str, str]:
    """(the checkout's HEAD, 12 hex digits; now as "YYYY-MM-DD HH:MM UTC")."""
    commit = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    return commit, dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
