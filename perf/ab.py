#!/usr/bin/env python3
"""Side-by-side runs of benchmark commands that print one JSON object each.

    python3 perf/ab.py ROUNDS "base=/tmp/base/bem_bench --count 1024 ..." \
                              "new=build/bin/bem_bench --count 1024 ..."

The commands run alternately, ROUNDS times each, so that a shared, noisy machine slows
them alike; then, per label, the median of every numeric field named in FIELDS (or all
top-level numbers) is printed, with the rounds' range.
"""
import json
import shlex
import statistics
import subprocess
import sys

FIELDS = None  # e.g. ["solve_in_fmm_evaluations", "gmres_iterations"]


def numbers(d, prefix=""):
    for k, v in d.items():
        if isinstance(v, bool):
            continue
        if isinstance(v, (int, float)):
            yield prefix + k, float(v)
        elif isinstance(v, dict):
            yield from numbers(v, prefix + k + ".")


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    rounds = int(sys.argv[1])
    runs = []
    for spec in sys.argv[2:]:
        label, _, cmd = spec.partition("=")
        runs.append((label, shlex.split(cmd)))
    seen = {label: {} for label, _ in runs}
    for _ in range(rounds):
        for label, cmd in runs:
            out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
            line = [l for l in out.splitlines() if l.startswith("{")][-1]
            for k, v in numbers(json.loads(line)):
                seen[label].setdefault(k, []).append(v)
    keys = FIELDS or sorted(set().union(*(s.keys() for s in seen.values())))
    for k in keys:
        row = []
        for label, _ in runs:
            v = seen[label].get(k)
            if v:
                row.append(f"{label} {statistics.median(v):.4g} [{min(v):.4g}, {max(v):.4g}]")
        print(f"{k}: " + " | ".join(row))


if __name__ == "__main__":
    main()
