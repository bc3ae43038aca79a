"""``simulate()`` of this tree against another git revision, side by side in one run.

Each revision runs in its own Python process (both are the package ``ftc_core``),
with the JIT warmed up; the processes alternate for ``--rounds`` rounds, so the
machine's load hits both alike. Every round times ``--runs`` calls of
``ftc_core.simulate`` on the default scenario (and ``--scenario`` overrides).
The other revision is checked out with ``git worktree`` into a temporary folder.

Usage: ``python bench/bench_revisions.py [--base REV] [--rounds N] [--runs M] [--scenario k=v ...]``
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, statistics, sys, time
import ftc_core
s = ftc_core.Scenario(**json.loads(sys.argv[1]))
ftc_core.simulate(s)
times = []
for _ in range(int(sys.argv[2])):
    t0 = time.perf_counter()
    ftc_core.simulate(s)
    times.append(time.perf_counter() - t0)
print(statistics.median(times))
"""


def median_time(tree: Path, overrides: dict, runs: int) -> float:
    """Median seconds of one ``simulate()`` with the ``ftc_core`` of ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, "-c", CHILD, json.dumps(overrides), str(runs)], cwd=tree, env=env,
                         capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def parse_value(text: str):
    """``"0.3"`` -> 0.3, ``"true"`` -> True, else the text."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return float(text)
    except ValueError:
        return text


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="HEAD~1", help="git revision to compare with (default HEAD~1)")
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--scenario", nargs="*", default=[], metavar="NAME=VALUE")
    opts = parser.parse_args(argv)
    overrides = {k: parse_value(v) for k, v in (item.split("=", 1) for item in opts.scenario)}
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "base"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(base), opts.base], check=True)
        try:
            for tree in (ROOT, base):                    # compile (or load numba's cache) before timing
                median_time(tree, overrides, 1)
            this, other = [], []
            for _ in range(opts.rounds):
                this.append(median_time(ROOT, overrides, opts.runs))
                other.append(median_time(base, overrides, opts.runs))
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)], check=True)
    a, b = statistics.median(this), statistics.median(other)
    print(f"simulate({overrides or 'default'}), {opts.rounds} alternating rounds of {opts.runs} runs")
    print(f"  this tree      median {a * 1e3:7.2f} ms   rounds: {' '.join(f'{x * 1e3:.2f}' for x in this)}")
    print(f"  {opts.base:<14} median {b * 1e3:7.2f} ms   rounds: {' '.join(f'{x * 1e3:.2f}' for x in other)}")
    print(f"  ratio this / {opts.base}: {a / b:.3f}")


if __name__ == "__main__":
    main()
