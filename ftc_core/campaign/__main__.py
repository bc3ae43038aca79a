"""``ftc-campaign`` (or ``python -m ftc_core.campaign``): run a campaign and write its table (``.parquet`` or ``.csv``).

Examples
--------
The fault amplitudes on a 41 x 25 grid, five noise seeds each, on the local cores::

    python -m ftc_core.campaign --vary fa1=-1:1:41 --vary fa2=-0.6:0.6:25 --seeds 5 --out results.parquet

Random draws, with replanning, on a Dask cluster::

    python -m ftc_core.campaign --sample fa1=-1:1 --sample noise=0:0.05 --n 10000 --set replan=true \\
        --out results.csv --scheduler tcp://host:8786
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import param

from ..scenario import Scenario
from .core import Campaign

TRUE, FALSE = ("true", "yes", "on", "1"), ("false", "no", "off", "0")


def convert(name: str, text: str):
    """``text`` as a value of the :class:`Scenario` parameter ``name`` (number, integer, boolean or word)."""
    if name not in Scenario.param or name == "name":
        raise ValueError(f"{name!r} is not a parameter of Scenario")
    p = Scenario.param[name]
    if isinstance(p, param.Boolean):
        if text.lower() not in TRUE + FALSE:
            raise ValueError(f"{name} is true or false, got {text!r}")
        return text.lower() in TRUE
    if isinstance(p, param.Integer):
        return int(text)
    if isinstance(p, param.Number):
        return float(text)
    return text


def split(assignment: str) -> tuple[str, str]:
    """``"name=text"`` -> ``("name", "text")``."""
    name, sep, text = assignment.partition("=")
    if not sep or not name or not text:
        raise ValueError(f"expected NAME=VALUE, got {assignment!r}")
    return name.strip(), text.strip()


def grid(assignment: str) -> tuple[str, list]:
    """``"name=start:stop:count"`` (evenly spaced, both ends included) or ``"name=v1,v2,..."``."""
    name, text = split(assignment)
    parts = text.split(":")
    if len(parts) == 3:
        start, stop, count = parts
        if int(count) < 1:
            raise ValueError(f"{name}: the count must be >= 1, got {count}")
        return name, np.linspace(float(start), float(stop), int(count)).tolist()
    if len(parts) != 1:
        raise ValueError(f"{name}: expected start:stop:count or v1,v2,..., got {text!r}")
    return name, [convert(name, v.strip()) for v in text.split(",")]


def span(assignment: str) -> tuple[str, tuple[float, float]]:
    """``"name=low:high"`` -> ``("name", (low, high))``."""
    name, text = split(assignment)
    low, sep, high = text.partition(":")
    if not sep:
        raise ValueError(f"{name}: expected low:high, got {text!r}")
    return name, (float(low), float(high))


def parser() -> argparse.ArgumentParser:
    """The command line's arguments."""
    ap = argparse.ArgumentParser(prog="ftc-campaign", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n\n".join(__doc__.split("\n\n")[1:]))
    cases = ap.add_mutually_exclusive_group()
    cases.add_argument("--vary", action="append", default=[], metavar="NAME=START:STOP:COUNT",
                       help="a Scenario parameter on an evenly spaced grid (or NAME=V1,V2,...); repeat for a "
                            "full factorial")
    cases.add_argument("--sample", action="append", default=[], metavar="NAME=LOW:HIGH",
                       help="a real Scenario parameter drawn uniformly in [LOW, HIGH] (with --n); repeatable")
    ap.add_argument("--n", type=int, default=100, help="number of random draws with --sample (default 100)")
    ap.add_argument("--draw-seed", type=int, default=0, help="seed of the random draws (default 0)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="a base value that is not varied (default: the Scenario defaults); repeatable")
    ap.add_argument("--seeds", type=int, default=1, help="noise seeds 0 .. SEEDS-1 per point (default 1)")
    ap.add_argument("--out", required=True, type=Path, help="output table: .parquet or .csv")
    ap.add_argument("--scheduler", help="address of a Dask scheduler, e.g. tcp://host:8786 (default: local "
                                        "processes)")
    ap.add_argument("--workers", type=int, help="local processes (default: the cores available)")
    ap.add_argument("--chunk-size", type=int, help="cases per task (default: from the number of cases)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def campaign_of(args: argparse.Namespace) -> Campaign:
    """The campaign the arguments describe."""
    base = Scenario(**dict((name, convert(name, text)) for name, text in map(split, args.set)))
    seeds = range(args.seeds)
    if args.sample:
        return Campaign.sampled(base, dict(map(span, args.sample)), n=args.n, seeds=seeds, draw_seed=args.draw_seed)
    return Campaign(base, dict(map(grid, args.vary)), seeds=seeds)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for bad arguments, 130 on Ctrl-C)."""
    ap = parser()
    args = ap.parse_args(argv)
    if args.out.suffix.lower() not in (".parquet", ".csv"):
        ap.error(f"--out must end in .parquet or .csv, got {str(args.out)!r}")
    try:
        campaign = campaign_of(args)
    except (ValueError, TypeError) as exc:
        ap.error(str(exc))
    options = dict(progress=not args.no_progress, workers=args.workers, chunk_size=args.chunk_size)
    try:
        if args.scheduler:
            from distributed import Client

            with Client(args.scheduler) as client:
                result = campaign.run(client=client, **options)
        else:
            result = campaign.run(**options)
    except KeyboardInterrupt:
        print("cancelled: nothing written", file=sys.stderr)
        return 130
    result.write(args.out)
    counts = {k: v for column in ("status", "verdict") for k, v in result.table[column].value_counts().items() if v}
    print(f"{len(result.table)} cases in {result.elapsed:.1f} s ({result.cases_per_second:.1f} cases/s) -> "
          f"{args.out}: {', '.join(f'{v} {k}' for k, v in counts.items())}")
    print(result.confusion().to_string())
    return 0


if __name__ == "__main__":
    sys.exit(main())
