"""The acrobike command line."""

from __future__ import annotations

import argparse
import sys


class UsageError(Exception):
    """A user's mistake: reported in one line with exit code 2."""


def _cmd_list(args) -> int:
    from .scenarios import SCENARIOS

    for name, make in SCENARIOS.items():
        print(f"{name:12s} {(make.__doc__ or '').splitlines()[0]}")
    return 0


def _cmd_run(args) -> int:
    import numpy as np

    from .direct import simulate_direct
    from .scenarios import SCENARIOS
    from .summary import summarize

    if args.scenario not in SCENARIOS:
        raise UsageError(f"unknown scenario {args.scenario!r}; `acrobike list` shows them")
    setup = SCENARIOS[args.scenario]()
    if args.stop_time is not None:
        setup.stop_time = args.stop_time
    try:
        rows = simulate_direct(setup)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    print(summarize(rows))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="acrobike", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("list", help="list the scenarios")
    p.set_defaults(func=_cmd_list)
    p = sub.add_parser("run", help="run a scenario")
    p.add_argument("scenario")
    p.add_argument("--stop-time", type=float, default=None, help="override the stop time, s")
    p.set_defaults(func=_cmd_run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except UsageError as exc:
        print(f"acrobike: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
