#!/usr/bin/env python3
"""Formats perf/results/fmm_table.jsonl (from fmm_table.sh) as the Markdown table of
perf/RESULTS.md, with the 2-thread speed-up measured in the same run."""
import json
import sys

rows = [json.loads(l) for l in open(sys.argv[1] if len(sys.argv) > 1 else "perf/results/fmm_table.jsonl")]
by = {(r["dist"], r["n"], r["eps"], r["threads"]): r for r in rows}
print("| dist | N | eps | p | setup 1T (s) | eval 1T (s) | pts/s 1T | eval pts/s 1T | setup 2T (s) | eval 2T (s) | speed-up 2T (setup+eval) | err pot | err grad | direct est. (s) |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for (dist, n, eps, t), r in sorted(by.items()):
    if t != 1:
        continue
    r2 = by.get((dist, n, eps, 2))
    s1, e1 = r["setup_seconds"], r["eval_seconds"]
    line = f"| {dist} | {n} | {eps:g} | {r['order']} | {s1:.3g} | {e1:.3g} | {r['points_per_second']:.3g} | {r['eval_points_per_second']:.3g} | "
    if r2:
        s2, e2 = r2["setup_seconds"], r2["eval_seconds"]
        line += f"{s2:.3g} | {e2:.3g} | {(s1 + e1) / (s2 + e2):.2f} | "
    else:
        line += "– | – | – | "
    line += f"{r['max_rel_err_potential']:.1e} | {r['max_rel_err_gradient']:.1e} | {r['direct_seconds_estimate']:.3g} |"
    print(line)
