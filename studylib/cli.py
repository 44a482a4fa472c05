"""``studylib`` command line: ``studylib list`` and ``studylib run [STUDY ...]``."""

from __future__ import annotations

import argparse
import sys

from . import parallel, runner, studies
from .params import ParameterError, parse_cli_value


def _list(_args) -> int:
    for study in studies.all_studies().values():
        print(f"{study.name}: {study.title}")
        print(f"  paper: {study.citation}")
        print(f"  notebook: {study.notebook}")
        defaults = study.defaults()
        types = study.params.types()
        print("  profiles: " + ", ".join(studies.PROFILES))
        print("  parameters (type: default | ci | paper):")
        for name in study.params.names():
            if name in runner.RESERVED:
                continue
            cols = [repr(defaults.get(name))]
            for prof in ("ci", "paper"):
                val = study.profiles.get(prof, {}).get(name)
                cols.append(repr(val) if val is not None else "·")
            print(f"    {name} ({types[name]}): " + " | ".join(cols))
    return 0


def _run(args) -> int:
    overrides = {}
    for text in args.param or []:
        name, _, value = text.partition("=")
        overrides[name.strip()] = parse_cli_value(value)
    try:
        outcomes = runner.run(args.studies or None, args.profile, args.out, overrides, args.data_dir,
                              jobs=args.jobs, scheduler=args.scheduler, progress=not args.quiet,
                              force=args.force)
    except (ParameterError, parallel.SchedulerUnreachable) as exc:
        print(f"studylib run: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("studylib run: interrupted; unfinished studies keep their previous outputs "
              "(<out>/<study>/<study>.failed.ipynb and run.failed.log beside them)", file=sys.stderr)
        return 130
    print()
    print(runner.summary(outcomes))
    failed = [o for o in outcomes if o.status not in ("ok", runner.SKIPPED)]
    for o in failed:
        print(f"FAILED {o.study}: {o.error} (log: {o.log})", file=sys.stderr)
    return 1 if failed else 0


def _fold_params(argv: list[str]) -> list[str]:
    """``-p NAME VALUE`` -> ``-p NAME=VALUE``, so that a VALUE such as ``-1e-3`` is not an option."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] == "--":
            return out + argv[i:]
        if argv[i] in ("-p", "--param") and i + 2 < len(argv) and argv[i + 1].isidentifier():
            out += [argv[i], f"{argv[i + 1]}={argv[i + 2]}"]
            i += 3
        else:
            out.append(argv[i])
            i += 1
    return out


def _param(text: str) -> str:
    name, eq, _ = text.partition("=")
    if not eq or not name.strip().isidentifier():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE or NAME VALUE, got {text!r}")
    return text


def _jobs(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number of at least 1, got {text!r}")
    return n


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="studylib", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="show the studies, their profiles and parameters").set_defaults(func=_list)
    p = sub.add_parser("run", help="execute study notebooks with papermill")
    p.add_argument("studies", nargs="*", metavar="STUDY", help="study names (default: all)")
    p.add_argument("--profile", default="default", choices=studies.PROFILES)
    p.add_argument("--out", default=None, help="output folder (default: figures/)")
    p.add_argument("--data-dir", default=None, help="data cache folder (default: data/)")
    p.add_argument("-p", "--param", action="append", type=_param, metavar="NAME=VALUE",
                   help="override one parameter (a Python literal); also -p NAME VALUE; repeatable")
    p.add_argument("-j", "--jobs", type=_jobs, default=None,
                   help="notebooks at a time, on a local cluster of as many single-threaded workers; "
                        f"1 runs them here, one after another (default: the number of cores, "
                        f"{parallel.default_jobs()}; with --scheduler, the cluster's threads)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on an existing Dask cluster (e.g. tcp://host:8786) instead; its workers "
                        "must see this checkout and the output folder")
    p.add_argument("-q", "--quiet", action="store_true", help="no live progress lines, only the summary")
    p.add_argument("--force", action="store_true",
                   help="run every chosen study, also those whose inputs (notebook, parameters, the studylib "
                        "source it imports, environment.lock) are unchanged since their outputs in --out")
    p.set_defaults(func=_run)
    args = parser.parse_args(_fold_params(list(sys.argv[1:] if argv is None else argv)))
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
