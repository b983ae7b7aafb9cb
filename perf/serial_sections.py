#!/usr/bin/env python3
"""Where a run leaves cores idle: the busiest thread's samples while no other thread ran.

    perf record -F 1000 --call-graph dwarf,8192 -o P.data build/bin/dynamics_bench ... --threads 2
    perf script -i P.data > P.txt
    python3 perf/serial_sections.py P.txt [--window 0.0007] [--top 30] [--frames 3]

perf samples each running thread at the given frequency (1 kHz: one sample a millisecond);
a thread that sleeps (an idle oneTBB worker) has no samples. A sample of the busiest thread
(the one that runs the time stepper's serial path) with no sample of any other thread
within --window seconds on either side was taken while the others idled: serial work.
Listed by the first --frames frames of the project's own code (mrf::) in its call chain,
with how many such samples each has. The share of the busiest thread's samples that were
alone bounds what running those parts in parallel could save of the wall time.
"""
import argparse
import bisect
import collections
import re


def samples_of(path):
    """(thread id, time, [frames, innermost first]) per sample of `perf script`."""
    out, cur = [], None
    header = re.compile(r"\S+\s+(\d+)\s+([\d.]+):")
    for line in open(path, errors="replace"):
        if not line.strip():
            if cur:
                out.append(cur)
            cur = None
        elif not line[0].isspace():
            m = header.match(line)
            cur = (int(m.group(1)), float(m.group(2)), []) if m else None
        elif cur is not None:
            parts = line.strip().split(" ", 1)
            if len(parts) > 1:
                cur[2].append(parts[1].rsplit(" (", 1)[0])
    if cur:
        out.append(cur)
    return out


def where(frames, depth):
    own = [re.sub(r"\+0x[0-9a-f]+$", "", re.sub(r"\(.*", "", f))[:90] for f in frames if "mrf::" in f]
    return " < ".join(own[:depth]) if own else (frames[0][:60] if frames else "?")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("script", help="output of perf script")
    ap.add_argument("--window", type=float, default=0.0007, help="seconds either side (default 0.0007)")
    ap.add_argument("--top", type=int, default=30)
    ap.add_argument("--frames", type=int, default=3)
    a = ap.parse_args()
    samples = samples_of(a.script)
    if not samples:
        raise SystemExit("no samples in " + a.script)
    threads = collections.Counter(s[0] for s in samples)
    main_tid = threads.most_common(1)[0][0]
    others = sorted(s[1] for s in samples if s[0] != main_tid)
    alone = collections.Counter()
    n_main = n_alone = 0
    for tid, t, frames in samples:
        if tid != main_tid:
            continue
        n_main += 1
        i = bisect.bisect_left(others, t)
        near = min((abs(others[j] - t) for j in (i - 1, i) if 0 <= j < len(others)), default=1e9)
        if near > a.window:
            n_alone += 1
            alone[where(frames, a.frames)] += 1
    print("samples per thread:", ", ".join(f"{tid} {n}" for tid, n in threads.most_common()))
    print(f"busiest thread {main_tid}: {n_alone} of {n_main} samples alone ({100 * n_alone / n_main:.1f} %)")
    for w, n in alone.most_common(a.top):
        print(f"{n:6d}  {w}")


if __name__ == "__main__":
    main()
