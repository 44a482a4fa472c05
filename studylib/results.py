"""The results contract: figures, tables, metrics, timings and the claims scorecard of one run.

A notebook opens a :class:`Run` after its parameters cell and saves everything through it::

    run = Run("04_haptic_wrist", P)            # P: the study's typed parameters
    run.figure(fig, "fig3")                    # fig3.png + fig3.pdf
    run.table("table1", header, rows)          # table1.csv + table1.md
    run.metrics["test_rmse"] = 0.12            # numbers a rerun reproduces
    run.timings["train_s"] = 31.0              # wall-clock numbers
    run.claim("q_alone", "...", paper_value=..., ours=..., holds=...)
    run.save()                                 # results.json

``results.json`` = {study, profile, params, commit, started, wall_s, figures, tables, metrics,
timings, claims: [{id, claim, paper_value, ours, holds, note}]}. :func:`validate` checks it and
:func:`write_index` renders every study's scorecard into ``figures/README.md``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import subprocess
import time
from pathlib import Path

from .paths import figures_root, repo_root

SCHEMA_KEYS = ("study", "profile", "params", "commit", "started", "wall_s", "figures", "tables",
               "metrics", "timings", "claims")
CLAIM_KEYS = ("id", "claim", "paper_value", "ours", "holds", "note")


def git_commit(root: Path | None = None) -> str:
    """HEAD of the checkout, with ``-dirty`` when tracked files differ from it; ``unknown`` if no git."""
    root = root or repo_root()
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                "studylib", "notebooks"], cwd=root, capture_output=True,
                               text=True, check=True).stdout.strip()
        return head + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _check_number_tree(obj, where: str) -> None:
    if isinstance(obj, dict):
        for k, v in obj.items():
            _check_number_tree(v, f"{where}.{k}")
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            _check_number_tree(v, f"{where}[{i}]")
    elif isinstance(obj, bool) or not isinstance(obj, (int, float)):
        raise TypeError(f"{where} must be a plain number (or dict/list of numbers), got {obj!r}")
    elif not math.isfinite(obj):
        raise ValueError(f"{where} is not finite: {obj!r}")


def _plain_numbers(obj):
    """numpy scalars/arrays → Python numbers/lists, recursively."""
    if isinstance(obj, dict):
        return {str(k): _plain_numbers(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain_numbers(v) for v in obj]
    if hasattr(obj, "tolist"):
        return _plain_numbers(obj.tolist())
    return obj


def _portable(path: str) -> str:
    """A path inside the checkout as relative to its root (results do not name the machine)."""
    if not path:
        return path
    try:
        return Path(path).resolve().relative_to(repo_root()).as_posix()
    except ValueError:
        return path


def format_value(v) -> str:
    """Compact human form of a claim value (numbers to 4 significant digits)."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(format_value(x) for x in v)
    return str(v)


def markdown_table(header, rows) -> str:
    cells = [[str(h) for h in header]] + [[format_value(c) for c in r] for r in rows]
    lines = ["| " + " | ".join(cells[0]) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in cells[1:]]
    return "\n".join(lines) + "\n"


def scorecard_markdown(claims) -> str:
    rows = [(c["id"], c["claim"], c["paper_value"], c["ours"],
             "✅ holds" if c["holds"] else "❌ does not hold", c["note"]) for c in claims]
    return markdown_table(("id", "claim (paper, in our words)", "paper", "ours", "holds", "note"), rows)


class Run:
    """Collects one notebook run's outputs in ``out_dir`` and writes ``results.json``."""

    def __init__(self, study: str, params, out_dir: str | os.PathLike | None = None):
        self.study = study
        self.params = params
        out = out_dir or getattr(params, "out_dir", "") or (repo_root() / "build" / "interactive" / study)
        self.out_dir = Path(out).resolve()
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        self._t0 = time.perf_counter()
        self.figures: list[str] = []
        self.tables: list[str] = []
        self.metrics: dict = {}
        self.timings: dict = {}
        self.claims: list[dict] = []

    # -- outputs ------------------------------------------------------------------------------
    def figure(self, fig, name: str, formats=("png", "pdf")) -> list[Path]:
        """Save a matplotlib figure as ``name.png`` and ``name.pdf`` (no timestamps inside)."""
        paths = []
        for ext in formats:
            path = self.out_dir / f"{name}.{ext}"
            meta = {"CreationDate": None} if ext == "pdf" else {"Software": None}
            fig.savefig(path, dpi=150, bbox_inches="tight", metadata=meta)
            paths.append(path)
            if path.name not in self.figures:
                self.figures.append(path.name)
        return paths

    def table(self, name: str, header, rows, caption: str = ""):
        """Write ``name.csv`` and ``name.md``; return the Markdown (display it in the notebook)."""
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(header)
        writer.writerows([[f"{c:.6g}" if isinstance(c, float) else c for c in r] for r in rows])
        (self.out_dir / f"{name}.csv").write_text(buf.getvalue())
        md = (f"**{caption}**\n\n" if caption else "") + markdown_table(header, rows)
        (self.out_dir / f"{name}.md").write_text(md)
        for fname in (f"{name}.csv", f"{name}.md"):
            if fname not in self.tables:
                self.tables.append(fname)
        return _Markdown(md)

    def claim(self, id: str, claim: str, paper_value, ours, holds: bool, note: str = "") -> dict:
        """Record one scorecard row; ``holds`` must be computed from our numbers."""
        if any(c["id"] == id for c in self.claims):
            raise ValueError(f"claim id {id!r} recorded twice")
        row = {"id": id, "claim": claim, "paper_value": _plain_numbers(paper_value),
               "ours": _plain_numbers(ours), "holds": bool(holds), "note": note}
        self.claims.append(row)
        return row

    # -- results.json -------------------------------------------------------------------------
    def document(self) -> dict:
        params = self.params.as_dict() if hasattr(self.params, "as_dict") else dict(self.params)
        params = {k: _portable(v) if k in ("out_dir", "data_dir") else v for k, v in params.items()}
        return {
            "study": self.study,
            "profile": params.get("profile", "custom"),
            "params": params,
            "commit": git_commit(),
            "started": self.started,
            "wall_s": round(time.perf_counter() - self._t0, 3),
            "figures": list(self.figures),
            "tables": list(self.tables),
            "metrics": _plain_numbers(self.metrics),
            "timings": _plain_numbers(self.timings),
            "claims": list(self.claims),
        }

    def save(self) -> Path:
        doc = self.document()
        validate(doc)
        path = self.out_dir / "results.json"
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(doc, indent=1, sort_keys=False) + "\n")
        os.replace(tmp, path)
        return path

    def scorecard(self):
        """The claims as a Markdown table (rendered by Jupyter)."""
        return _Markdown(scorecard_markdown(self.claims))


class _Markdown(str):
    """A str that Jupyter renders as Markdown (no IPython import needed here)."""

    def _repr_markdown_(self):
        return str(self)


def validate(doc: dict) -> None:
    """Raise ValueError/TypeError unless ``doc`` follows the results contract."""
    missing = [k for k in SCHEMA_KEYS if k not in doc]
    if missing:
        raise ValueError(f"results.json lacks {', '.join(missing)}")
    for key, tp in (("study", str), ("profile", str), ("params", dict), ("commit", str),
                    ("started", str), ("figures", list), ("tables", list), ("metrics", dict),
                    ("timings", dict), ("claims", list)):
        if not isinstance(doc[key], tp):
            raise TypeError(f"results.json: {key} must be a {tp.__name__}")
    if isinstance(doc["wall_s"], bool) or not isinstance(doc["wall_s"], (int, float)):
        raise TypeError("results.json: wall_s must be a number")
    _check_number_tree(doc["metrics"], "metrics")
    _check_number_tree(doc["timings"], "timings")
    for i, c in enumerate(doc["claims"]):
        if not isinstance(c, dict) or set(c) != set(CLAIM_KEYS):
            raise ValueError(f"claims[{i}] must have exactly the keys {', '.join(CLAIM_KEYS)}")
        if not isinstance(c["holds"], bool):
            raise TypeError(f"claims[{i}].holds must be true or false")
        for k in ("id", "claim", "note"):
            if not isinstance(c[k], str):
                raise TypeError(f"claims[{i}].{k} must be a string")


def load(path) -> dict:
    doc = json.loads(Path(path).read_text())
    validate(doc)
    return doc


def write_index(out_root: str | os.PathLike | None = None) -> Path:
    """Regenerate ``<out_root>/README.md``: each study's scorecard, with links to its outputs."""
    root = Path(out_root) if out_root else figures_root()
    parts = ["# Regenerated results\n",
             "Written by `studylib run` from each study's `results.json`; do not edit by hand.\n"]
    docs = []
    for path in sorted(root.glob("*/results.json")):
        try:
            docs.append((path.parent.name, load(path)))
        except (ValueError, TypeError) as exc:
            parts.append(f"\n## {path.parent.name}\n\n`results.json` is invalid: {exc}\n")
    if docs:
        rows = [(f"[{name}](#{name.lower()})", d["profile"],
                 f"{sum(c['holds'] for c in d['claims'])} / {len(d['claims'])}",
                 d["commit"][:12], f"{d['wall_s']:.0f} s") for name, d in docs]
        parts.append("\n" + markdown_table(("study", "profile", "claims holding", "commit", "wall"), rows))
    for name, d in docs:
        links = " · ".join(f"[{f}]({name}/{f})" for f in d["figures"] + d["tables"] if not f.endswith(".pdf"))
        parts.append(f"\n## {name}\n\nProfile `{d['profile']}`, commit `{d['commit'][:12]}`, "
                     f"{d['wall_s']:.0f} s.\n\n" + scorecard_markdown(d["claims"]) +
                     (f"\nOutputs: {links}\n" if links else ""))
    path = root / "README.md"
    root.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(parts))
    return path
