#!/usr/bin/env python3
"""What held the steps of a window: a summary of `dynamics_bench --attempts FILE`.

    python3 perf/attempts.py FILE [--cap 3] [--tolerance 0.003]

Per attempt the CSV has the error the controller judged, the root mean square over the
particles and the particles' largest errors by rank (e1, e2, ..., e100). With the rms
norm and its cap (docs/dynamics.md, "The cap") the judged error is max(rms, e1 / cap),
so this says
- how often the cap decided (e1 / cap above the rms), and where the worst particle stood
  (touching a neighbour or a wall, closing in on one, elsewhere);
- the ceiling of any scheme that took the N worst particles out of the step's error
  control (a multirate or a local implicit step for them): the step the controller would
  then allow, judged by max(rms_without_N, e_{N+1} / cap) instead of max(rms, e1 / cap)
  (rms_without_N: the rms over the other particles), as a factor on h, the local error
  going as h^3. It is the error side only: it says nothing of stability, nor of what
  the N particles would cost.
"""
import csv
import statistics
import sys


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    path, args = sys.argv[1], sys.argv[2:]
    cap, tol = 3.0, 0.003
    while args:
        if args[0] == "--cap":
            cap, args = float(args[1]), args[2:]
        elif args[0] == "--tolerance":
            tol, args = float(args[1]), args[2:]
        else:
            sys.exit(__doc__)
    with open(path) as f:
        rows = [r for r in csv.DictReader(f) if r["rms"]]
    if not rows:
        sys.exit(f"{path}: no attempt with an error estimate")
    n = len(rows)
    accepted = sum(r["accepted"] == "1" for r in rows)
    decided = sum(float(r["e1"]) / cap > float(r["rms"]) for r in rows)
    print(f"{n} attempts with an error estimate, {accepted} accepted; "
          f"the cap decided {decided} ({100 * decided / n:.0f} %); "
          f"rms above the tolerance in {sum(float(r['rms']) > tol for r in rows)}")
    kinds = {}
    for r in rows:
        gap, closing = float(r["worst_gap"]), float(r["worst_closing"])
        if r["worst_touching"] == "1":
            kind = "touching a wall" if r["worst_neighbour"] == "-1" else "touching a neighbour"
        elif closing > 0.5 and gap < 1:
            kind = "closing in on a neighbour within 1 R"
        else:
            kind = "elsewhere"
        key = (kind, r["accepted"] == "1")
        kinds[key] = kinds.get(key, 0) + 1
    for (kind, ok), count in sorted(kinds.items()):
        print(f"  worst particle {kind}, {'accepted' if ok else 'rejected'}: {count}")
    speeds = [float(r["worst_speed"]) for r in rows]
    print(f"  its speed: median {statistics.median(speeds):.2f} R/tau, largest {max(speeds):.2f}")
    print("step factor with the N worst particles out of the error control "
          "(median [range] over the attempts):")
    for N in (1, 2, 4, 9, 19, 49, 99):
        factors = []
        for r in rows:
            now = max(float(r["rms"]), float(r["e1"]) / cap)
            without = max(float(r[f"rms_without_{N}"]), float(r[f"e{N + 1}"]) / cap)
            factors.append((now / without) ** (1 / 3))
        print(f"  N = {N:3d}: x{statistics.median(factors):.2f} "
              f"[{min(factors):.2f}-{max(factors):.2f}]")


if __name__ == "__main__":
    main()
