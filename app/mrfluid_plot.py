#!/usr/bin/env python3
"""The figures of `mrfluid plot` (docs/analysis.md), after the seed paper's (Ly et al. 1999):

  snapshots-<run>.<fmt>   microstructure at chosen times, particles coloured by cluster
                          (chain_id of trajectory.h5; seed Fig. 1-3)
  mu_eff.<fmt>            mu_eff(t) of every run with its fit A (1 - exp(-t/t1)) + C (Fig. 4)
  kinetic_energy.<fmt>    E(t) of every run with its fit A exp(-t/t1) + C (Fig. 6)
  t1.<fmt>                t1 against the area fraction with the power law A phi^-n + C
                          (solid) and the line A phi^-n (dashed),
                          from mu_eff and from E (Fig. 5, 7), when the analysis has one
  mu_eff_against.<fmt>    with --study (a study that varies a key): mu_eff at t_end per case
                          against the key's values, mean and spread over the seeds

`mrfluid plot DIR...` runs the analysis, writes it to FIGDIR/analysis.json and calls

  mrfluid_plot.py --analysis FIGDIR/analysis.json --out FIGDIR [--format png,svg] [--times T,...]
                  [--study DIR/study.json]

Reads each run's observables.csv and trajectory.h5 (docs/output.md). Needs h5py, numpy and
matplotlib (Debian: python3-h5py, python3-matplotlib).
"""
import argparse
import json
import math
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

SINGLE = "0.78"  # grey: a particle in no cluster


def fail(message):
    sys.exit(f"mrfluid_plot.py: error: {message}")


def text(value):
    """An HDF5 string attribute as str (h5py gives fixed-length strings as bytes)."""
    return value.decode() if isinstance(value, bytes) else str(value)


def read_observables(run):
    path = os.path.join(run["dir"], "observables.csv")
    try:
        data = np.genfromtxt(path, delimiter=",", names=True, invalid_raise=True)
    except (OSError, ValueError) as e:
        fail(f"{path}: {e}")
    return np.atleast_1d(data)


def label(run):
    phi = run["area_fraction"]
    name = run["name"]
    return f"{name} (φ = {phi:.3f})" if phi is not None else name


def fitted(fit):
    """The fit's parameters (A, rate, C) as numbers, or None when there is none."""
    if "error" in fit:
        return None
    rate = "n" if "n" in fit else "t1"  # a power law also lists its runs' t1
    values = [fit[p]["value"] for p in ("A", rate, "C")]
    return None if any(v is None for v in values) else values


def with_error(p, digits=3):
    if p["std_error"] is None:
        return f"{p['value']:.{digits}g}"
    return f"{p['value']:.{digits}g} ± {p['std_error']:.2g}"


def save(fig, out, stem, formats, written):
    for fmt in formats:
        path = os.path.join(out, f"{stem}.{fmt}")
        fig.savefig(path, dpi=150)
        written.append(path)
    plt.close(fig)


def frames_at(times, wanted):
    """Indices of the frames nearest to the wanted times; first, middle and last by default."""
    if not wanted:
        picks = [0, len(times) // 2, len(times) - 1]
    else:
        picks = [int(np.argmin(np.abs(times - t))) for t in wanted]
    return sorted(set(picks))


def snapshots(run, wanted, out, formats, written):
    path = os.path.join(run["dir"], "trajectory.h5")
    if not os.path.exists(path):
        print(f"mrfluid_plot.py: warning: {path} missing: no snapshots of {run['name']}",
              file=sys.stderr)
        return
    with h5py.File(path, "r") as f:
        group = f["particles/all"]
        times = group["position/time"][:]
        time_unit = text(group["position/time"].attrs["unit"])
        length_unit = text(group["position/value"].attrs["unit"])
        picks = frames_at(times, wanted)
        positions = [group["position/value"][k] for k in picks]
        chains = [group["chain_id/value"][k] for k in picks]
    radius = run["radius"]
    box = run["box"]
    if box is not None:
        width, height = box
    else:  # free space: the extent of the particles
        every = np.concatenate(positions)
        width, height = np.ptp(every[:, 0]) + 4 * radius, np.ptp(every[:, 1]) + 4 * radius
    aspect = height / width
    fig, axes = plt.subplots(len(picks), 1, figsize=(7.5, (7.5 * aspect + 0.6) * len(picks)),
                             squeeze=False, layout="constrained")
    palette = plt.get_cmap("tab20").colors
    for ax, k, xy, chain in zip(axes[:, 0], picks, positions, chains):
        sizes = np.bincount(chain)
        colours = [SINGLE if sizes[c] < 2 else palette[c % len(palette)] for c in chain]
        ax.add_collection(EllipseCollection(
            np.full(len(xy), 2 * radius), np.full(len(xy), 2 * radius), np.zeros(len(xy)),
            units="xy", offsets=xy, offset_transform=ax.transData, facecolors=colours,
            edgecolors="0.2", linewidths=0.2))
        if box is not None:
            ax.set_xlim(0, width)
            ax.set_ylim(0, height)
        else:
            ax.set_xlim(xy[:, 0].min() - 2 * radius, xy[:, 0].max() + 2 * radius)
            ax.set_ylim(xy[:, 1].min() - 2 * radius, xy[:, 1].max() + 2 * radius)
        ax.set_aspect("equal")
        clusters = int(np.sum(sizes >= 2))
        ax.set_title(f"t = {times[k]:.4g} {time_unit}: {clusters} clusters, largest "
                     f"{int(sizes.max())} particles", fontsize=9)
        ax.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel(f"x ({length_unit}); field H0 along +y", fontsize=8)
    fig.suptitle(label(run), fontsize=10)
    save(fig, out, f"snapshots-{run['name']}", formats, written)


def relaxation(runs, observable, out, formats, written):
    """mu_eff(t) (Fig. 4) or E(t) (Fig. 6) of every run with its fit."""
    fig, ax = plt.subplots(figsize=(6.5, 4.5), layout="constrained")
    drawn = 0
    for i, run in enumerate(runs):
        rows = read_observables(run)
        t, y = rows["t"], rows[observable]
        if np.all(np.isnan(y)):
            continue
        colour = f"C{i % 10}"
        ax.plot(t, y, ".", ms=2, color=colour, label=label(run))
        fit = run["fits"][observable]
        params = fitted(fit)
        if params is not None:
            A, t1, C = params
            tt = np.linspace(t.min(), t.max(), 300)
            model = A * (1 - np.exp(-tt / t1)) + C if observable == "mu_eff" else A * np.exp(-tt / t1) + C
            ax.plot(tt, model, "-", lw=1, color=colour,
                    label=f"fit: t1 = {with_error(fit['t1'])} {fit['t1']['unit']}")
        drawn += 1
    if drawn == 0:
        plt.close(fig)
        return
    time_unit = runs[0]["units"]["time"]
    ax.set_xlabel(f"t ({time_unit})")
    if observable == "mu_eff":
        ax.set_ylabel("μ_eff / μ0")
        ax.set_title("μ_eff(t) ≈ A (1 − exp(−t/t1)) + C", fontsize=10)
    else:
        ax.set_ylabel(f"E ({runs[0]['units']['kinetic_energy']})")
        ax.set_yscale("log")
        ax.set_title("E(t) ≈ A exp(−t/t1) + C", fontsize=10)
    ax.legend(fontsize=7)
    save(fig, out, observable, formats, written)


def relaxation_times(analysis, out, formats, written):
    """t1 against the area fraction with the power laws (Fig. 5, 7)."""
    laws = analysis["power_law"]
    if all(fitted(law) is None for law in laws.values()):
        print("mrfluid_plot.py: no t1(phi) figure: " + laws["mu_eff"].get("error", "no fit"),
              file=sys.stderr)
        return
    fig, ax = plt.subplots(figsize=(6, 4.5), layout="constrained")
    time_unit = analysis["runs"][0]["units"]["time"]
    for i, (observable, name) in enumerate((("mu_eff", "μ_eff"), ("kinetic_energy", "E"))):
        points = [(run["area_fraction"], run["fits"][observable]["t1"])
                  for run in analysis["runs"]
                  if run["area_fraction"] is not None and run["fits"][observable].get("converged")]
        if not points:
            continue
        phi = np.array([p for p, _ in points])
        t1 = np.array([q["value"] for _, q in points])
        err = np.array([q["std_error"] if q["std_error"] is not None else 0 for _, q in points])
        colour = f"C{i}"
        ax.errorbar(phi, t1, yerr=err, fmt="o", color=colour, ms=4, capsize=2,
                    label=f"t1 from {name}")
        params = fitted(laws[observable])
        if params is not None:
            A, n, C = params
            pp = np.geomspace(phi.min(), phi.max(), 200)
            law = laws[observable]
            ax.plot(pp, A * pp ** -n + C, "-", color=colour, lw=1,
                    label=f"A φ^−n + C: n = {with_error(law['n'])}")
            line = law.get("without_offset", {})
            if "error" not in line and line.get("n", {}).get("value") is not None:
                ax.plot(pp, line["A"]["value"] * pp ** -line["n"]["value"], "--", color=colour,
                        lw=1, label=f"A φ^−n: n = {with_error(line['n'])}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("area fraction φ")
    ax.set_ylabel(f"t1 ({time_unit})")
    ax.set_title("relaxation time against area fraction (seed eq. 4.2)", fontsize=10)
    ax.legend(fontsize=8)
    save(fig, out, "t1", formats, written)


def against(study, out, formats, written):
    """mu_eff at t_end of every case against the study's varied key (its [vary] values)."""
    table = study.get("mu_eff_against")
    if not table:
        return
    values, tags = table["values"], table["tags"]
    try:
        x = [float(v) for v in values]
        numeric = True
    except ValueError:
        x, numeric = list(range(len(values))), False
    fig, ax = plt.subplots(figsize=(6, 4.5), layout="constrained")
    for row in table["cases"]:
        points = [(xi, row["mu_eff_final"][v]) for xi, v in zip(x, values)
                  if v in row["mu_eff_final"] and row["mu_eff_final"][v]["mean"] is not None]
        if not points:
            continue
        mean = [p["mean"] for _, p in points]
        sd = [p["std_dev"] or 0 for _, p in points]
        phi = row["area_fraction"]
        name = row["case"] + (f" (φ = {phi:.3f})" if phi is not None else "")
        ax.errorbar([xi for xi, _ in points], mean, yerr=sd, fmt="o-", ms=4, capsize=2,
                    label=name)
    if numeric and min(x) > 0 and max(x) >= 4 * min(x):
        ax.set_xscale("log")
    ax.set_xticks(x, [f"{t}\n{v}" for t, v in zip(tags, values)])
    ax.minorticks_off()
    ax.set_xlabel(table["key"])
    ax.set_ylabel("μ_eff at t_end")
    ax.set_title(f"μ_eff at the end of each run against {table['key']}", fontsize=10)
    ax.legend(fontsize=8)
    save(fig, out, "mu_eff_against", formats, written)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--analysis", required=True, help="analysis JSON of mrfluid analyze")
    parser.add_argument("--out", required=True, help="directory for the figures")
    parser.add_argument("--format", default="png,svg", help="comma-separated: png, svg, pdf")
    parser.add_argument("--times", default="", help="snapshot times, comma-separated")
    parser.add_argument("--study", default="", help="study.json of mrfluid study")
    args = parser.parse_args()
    formats = [f for f in args.format.split(",") if f]
    try:
        wanted = [float(t) for t in args.times.split(",") if t]
    except ValueError:
        fail(f"--times {args.times}: expected numbers separated by commas")
    if any(not math.isfinite(t) for t in wanted):
        fail(f"--times {args.times}: not finite")
    with open(args.analysis) as f:
        analysis = json.load(f)
    os.makedirs(args.out, exist_ok=True)
    runs = sorted(analysis["runs"],
                  key=lambda r: (r["area_fraction"] is None, r["area_fraction"] or 0, r["name"]))
    names = [run["name"] for run in runs]
    for i, run in enumerate(runs):  # runs of the same name (a/out, b/out) get a number
        if names.count(run["name"]) > 1:
            run["name"] = f"{run['name']}-{i + 1}"
    written = []
    for run in runs:
        snapshots(run, wanted, args.out, formats, written)
    relaxation(runs, "mu_eff", args.out, formats, written)
    relaxation(runs, "kinetic_energy", args.out, formats, written)
    relaxation_times(analysis, args.out, formats, written)
    if args.study:
        with open(args.study) as f:
            against(json.load(f), args.out, formats, written)
    for path in written:
        print(path)


if __name__ == "__main__":
    main()
