#!/usr/bin/env python3
"""A run's wall time by stretch of simulated time, from its observables.csv.

    python3 perf/phases.py RUN_DIR [--tau SECONDS] [EDGE ...]

EDGEs are in tau (summary.json's units.tau_seconds, or --tau for a run still going, which
has no summary.json yet; in reduced runs t is in tau already),
default 0 1 10 40 62 142. Per stretch: accepted steps, rejected steps, median dt and the
wall seconds its steps took (the wall_seconds column, which counts all invocations of a
resumed run). The 30 % case's table in perf/RESULTS.md ("The 30 % case's late phase")
came from this.
"""
import csv
import json
import os
import statistics
import sys


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    run, args = sys.argv[1], sys.argv[2:]
    tau = None
    if args[:1] == ["--tau"]:
        tau, args = float(args[1]), args[2:]
    edges = [float(e) for e in args] or [0, 1, 10, 40, 62, 142]
    if tau is None:
        with open(os.path.join(run, "summary.json")) as f:
            tau = json.load(f)["units"].get("tau_seconds") or 1.0  # null in reduced runs
    with open(os.path.join(run, "observables.csv")) as f:
        rows = list(csv.DictReader(f))
    t = [float(r["t"]) / tau for r in rows]
    print("| t (tau) | steps | rejected | median dt (tau) | wall (s) |")
    print("| --- | --- | --- | --- | --- |")
    for lo, hi in zip(edges, edges[1:]):
        idx = [i for i, x in enumerate(t) if lo <= x < hi or (hi == edges[-1] and x == hi)]
        if not idx:
            continue
        before = idx[0] - 1
        wall0 = float(rows[before]["wall_seconds"]) if before >= 0 else 0.0
        rej0 = float(rows[before]["rejected"]) if before >= 0 else 0.0
        wall = float(rows[idx[-1]]["wall_seconds"]) - wall0
        rejected = float(rows[idx[-1]]["rejected"]) - rej0
        dt = statistics.median(float(rows[i]["dt"]) / tau for i in idx)
        print(f"| {lo:g}–{hi:g} | {len(idx)} | {rejected:.0f} | {dt:.3g} | {wall:.0f} |")


if __name__ == "__main__":
    main()
