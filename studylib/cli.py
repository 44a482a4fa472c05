"""``studylib`` command line: ``studylib list`` and ``studylib run [STUDY ...]``."""

from __future__ import annotations

import argparse
import logging
import sys

from . import runner, studies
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
            if name in ("profile", "out_dir", "data_dir"):
                continue
            cols = [repr(defaults.get(name))]
            for prof in ("ci", "paper"):
                val = study.profiles.get(prof, {}).get(name)
                cols.append(repr(val) if val is not None else "·")
            print(f"    {name} ({types[name]}): " + " | ".join(cols))
    return 0


def _run(args) -> int:
    if not args.quiet:  # echo the notebooks' own output (papermill logs it at INFO)
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(message)s"))
        log = logging.getLogger("papermill")
        log.addHandler(handler)
        log.setLevel(logging.INFO)
    overrides = {}
    for name, value in args.param or []:
        overrides[name] = parse_cli_value(value)
    try:
        outcomes = runner.run(args.studies or None, args.profile, args.out, overrides, args.data_dir,
                              log_output=not args.quiet, progress_bar=True)
    except ParameterError as exc:
        print(f"studylib run: {exc}", file=sys.stderr)
        return 2
    print()
    print(runner.summary(outcomes))
    failed = [o for o in outcomes if o.status != "ok"]
    for o in failed:
        print(f"FAILED {o.study}: {o.error}", file=sys.stderr)
    return 1 if failed else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="studylib", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="show the studies, their profiles and parameters").set_defaults(func=_list)
    p = sub.add_parser("run", help="execute study notebooks with papermill")
    p.add_argument("studies", nargs="*", metavar="STUDY", help="study names (default: all)")
    p.add_argument("--profile", default="default", choices=studies.PROFILES)
    p.add_argument("--out", default=None, help="output folder (default: figures/)")
    p.add_argument("--data-dir", default=None, help="data cache folder (default: data/)")
    p.add_argument("-p", "--param", nargs=2, action="append", metavar=("NAME", "VALUE"),
                   help="override one parameter (Python literal), repeatable")
    p.add_argument("-q", "--quiet", action="store_true", help="do not echo notebook output")
    p.set_defaults(func=_run)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
