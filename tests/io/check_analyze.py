"""End-to-end tests of `mrfluid analyze` and `mrfluid plot` (ctest runs one mode per test).

  check_analyze.py run MRFLUID CASE      a real run of CASE: summary.json carries both fits;
                                         analyze prints the table, --json the same fields,
                                         --out FILE the same object, --t-min drops rows;
                                         missing and garbled files are errors (exit 2 / 1,
                                         nothing written); plot writes PNG and SVG figures
  check_analyze.py seed MRFLUID EXAMPLES the seed's five cases (EXAMPLES/seed-*.toml) as the
                                         config.toml of runs whose observables.csv is
                                         synthetic, with known A, t1, C per run (t1 from a
                                         known power law) and seeded noise: analyze gives
                                         the seed's area fractions and recovers every
                                         parameter within 4 standard errors; plot draws t1(phi)
"""
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import numpy as np

HEADER = ("step,t,dt,mu_eff,mu_eff_flux,kinetic_energy,min_gap,lyapunov,gmres_iterations,"
          "gmres_residual,rejected,clusters,mean_cluster,largest_cluster,bond_orientation,"
          "wall_seconds")
PNG = b"\x89PNG\r\n\x1a\n"


def mrfluid(exe, *args, expect=0):
    p = subprocess.run([exe, *args], capture_output=True, text=True, timeout=600, errors="backslashreplace")
    sys.stderr.write(p.stderr)
    assert p.returncode == expect, f"exit {p.returncode}, expected {expect}: {args}\n{p.stderr}"
    if expect != 0:
        assert p.stderr.startswith("mrfluid: error: "), p.stderr
        assert p.stdout == "", p.stdout
    return p


def check_fit(fit, rate, y_unit, time_unit):
    assert "error" not in fit, fit
    for name in ("A", rate, "C"):
        p = fit[name]
        assert isinstance(p["value"], float) and math.isfinite(p["value"]), fit
        assert p["std_error"] is None or p["std_error"] >= 0, fit
    assert fit["A"]["unit"] == y_unit and fit["C"]["unit"] == y_unit
    assert fit[rate]["unit"] == (time_unit if rate == "t1" else "1")
    assert fit["points"] >= 3 and fit["rss"] >= 0 and isinstance(fit["converged"], bool)
    assert fit["status"] and len(fit["covariance"]) == 3


def check_figures(out, names):
    for name in names:
        with open(os.path.join(out, name + ".png"), "rb") as f:
            assert f.read(8) == PNG, f"{name}.png is not a PNG"
        root = ET.parse(os.path.join(out, name + ".svg")).getroot()
        assert root.tag.endswith("svg"), f"{name}.svg: root {root.tag}"


def check_run(exe, case):
    with tempfile.TemporaryDirectory() as tmp:
        run = os.path.join(tmp, "tiny")
        mrfluid(exe, "run", case, "--out", run)
        with open(os.path.join(run, "summary.json")) as f:
            summary = json.load(f)
        accepted = summary["accepted"]
        fits = summary["fits"]
        check_fit(fits["mu_eff"], "t1", "1", "tau")
        check_fit(fits["kinetic_energy"], "t1", "R^2/tau^2", "tau")
        assert fits["mu_eff"]["points"] == accepted

        table = mrfluid(exe, "analyze", run).stdout
        assert "4 particles" in table and "mu_eff(t) = A (1 - exp(-t/t1)) + C" in table, table
        assert "t1 from mu_eff = A phi^-n + C: no fit" in table, table  # one run only

        analysis = json.loads(mrfluid(exe, "analyze", run, "--json").stdout)
        (r,) = analysis["runs"]
        assert r["particles"] == 4 and r["completed"] and r["rows"] == accepted
        assert math.isclose(r["area_fraction"], 4 * math.pi / 144, rel_tol=1e-12)
        assert r["units"] == {"system": "reduced", "length": "R", "time": "tau",
                              "kinetic_energy": "R^2/tau^2"}
        assert r["radius"] == 1 and r["box"] == [12, 12]
        # The same fit as at the end of the run, from the same file.
        assert r["fits"]["mu_eff"] == fits["mu_eff"]
        assert "error" in analysis["power_law"]["mu_eff"]

        out = os.path.join(tmp, "analysis.json")
        mrfluid(exe, "analyze", run, "--out", out)
        with open(out) as f:
            assert json.load(f) == analysis

        # --t-min leaves out the rows before it.
        with open(os.path.join(run, "observables.csv")) as f:
            t = [float(line.split(",")[1]) for line in f.read().splitlines()[1:]]
        t_min = t[len(t) // 3]
        cut = json.loads(mrfluid(exe, "analyze", run, "--json", "--t-min", str(t_min)).stdout)
        assert cut["runs"][0]["fits"]["mu_eff"]["points"] == sum(ti >= t_min for ti in t)

        # Errors: a directory that is not there or not a run's (2), a garbled file (1).
        missing = os.path.join(tmp, "missing.json")
        p = mrfluid(exe, "analyze", os.path.join(tmp, "nowhere"), "--out", missing, expect=2)
        assert "nowhere: no such directory" in p.stderr
        p = mrfluid(exe, "analyze", tmp, "--out", missing, expect=2)
        assert "not the output directory of a run (no config.toml)" in p.stderr
        bad = os.path.join(tmp, "bad")
        shutil.copytree(run, bad)
        with open(os.path.join(bad, "observables.csv")) as f:
            lines = f.read().splitlines()
        fields = lines[3].split(",")
        fields[3] = "1.2x"
        lines[3] = ",".join(fields)
        with open(os.path.join(bad, "observables.csv"), "w") as f:
            f.write("\n".join(lines) + "\n")
        p = mrfluid(exe, "analyze", run, bad, "--out", missing, expect=1)
        assert "observables.csv:4: mu_eff = '1.2x' is not a finite number" in p.stderr, p.stderr
        with open(os.path.join(bad, "observables.csv"), "w") as f:
            f.write("step,t\n1,0.1\n")
        p = mrfluid(exe, "analyze", bad, expect=1)
        assert "observables.csv:1: no column 'mu_eff'" in p.stderr, p.stderr
        assert not os.path.exists(missing), "an analysis that failed wrote its file"

        figures = os.path.join(tmp, "figures")
        p = mrfluid(exe, "plot", run, "--out", figures, "--times", "0,1")
        check_figures(figures, ["snapshots-tiny", "mu_eff", "kinetic_energy"])
        with open(os.path.join(figures, "analysis.json")) as f:
            assert json.load(f)["runs"][0]["fits"] == analysis["runs"][0]["fits"]
        mrfluid(exe, "plot", run, "--out", os.path.join(tmp, "f2"), "--format", "gif", expect=2)
        assert not os.path.exists(os.path.join(tmp, "f2"))


# The seed's mu_eff amplitudes and offsets (SPEC §6) and its power law from mu_eff;
# E(t) decays with t1 / 2 from 1e-13 J/m to 1e-16 J/m.
SEED = {"05": (0.096, 1.12), "10": (0.25, 1.26), "15": (0.37, 1.41), "20": (0.53, 1.59),
        "30": (0.77, 2.01)}
LAW = (0.0037, 0.95, -0.01)
FRACTIONS = {"05": 170, "10": 341, "15": 511, "20": 682, "30": 1024}
AREA = 2.37e-4 * 1e-4
R = 1.5e-6


def synthetic_run(dir, example, phi, A, C, rng):
    os.makedirs(dir)
    shutil.copy(example, os.path.join(dir, "config.toml"))
    t1 = LAW[0] * phi ** -LAW[1] + LAW[2]
    rows = [HEADER]
    n = 400
    for i in range(1, n + 1):
        t = 0.09 * i / n
        mu = A * (1 - math.exp(-t / t1)) + C + 1e-3 * rng.gauss(0, 1)
        e = 1e-13 * math.exp(-2 * t / t1) + 1e-16 + 1e-15 * rng.gauss(0, 1)
        rows.append(f"{i},{t!r},{0.09 / n!r},{mu!r},{mu!r},{e!r},6e-08,0,10,1e-7,0,1,1,1,0,1")
    with open(os.path.join(dir, "observables.csv"), "w") as f:
        f.write("\n".join(rows) + "\n")
    return t1


def within(p, truth, k=4):
    assert p["std_error"] is not None and p["std_error"] > 0, p
    assert abs(p["value"] - truth) < k * p["std_error"], (p, truth)


def check_seed(exe, examples):
    rng = random.Random(5)
    with tempfile.TemporaryDirectory() as tmp:
        dirs, truth = [], {}
        for pct, count in FRACTIONS.items():
            phi = count * math.pi * R * R / AREA
            d = os.path.join(tmp, f"seed-{pct}")
            truth[d] = (phi, *SEED[pct], synthetic_run(
                d, os.path.join(examples, f"seed-{pct}.toml"), phi, *SEED[pct], rng))
            dirs.append(d)
        analysis = json.loads(mrfluid(exe, "analyze", *dirs, "--json").stdout)
        for run in analysis["runs"]:
            phi, A, C, t1 = truth[run["dir"]]
            assert math.isclose(run["area_fraction"], phi, rel_tol=1e-12), run["area_fraction"]
            assert run["units"]["time"] == "s" and run["units"]["kinetic_energy"] == "J/m"
            assert not run["completed"]  # no summary.json
            mu, e = run["fits"]["mu_eff"], run["fits"]["kinetic_energy"]
            assert mu["converged"] and e["converged"], (mu["status"], e["status"])
            within(mu["A"], A), within(mu["t1"], t1), within(mu["C"], C)
            within(e["A"], 1e-13), within(e["t1"], t1 / 2), within(e["C"], 1e-16)
        law = analysis["power_law"]["mu_eff"]
        assert law["converged"] and law["points"] == 5, law
        assert law["runs"] == [f"seed-{p}" for p in FRACTIONS]
        within(law["A"], LAW[0]), within(law["n"], LAW[1]), within(law["C"], LAW[2])
        law_e = analysis["power_law"]["kinetic_energy"]  # t1 / 2: A and C halve, n stays
        within(law_e["n"], LAW[1]), within(law_e["A"], LAW[0] / 2)
        assert law["A"]["unit"] == "s" and law["n"]["unit"] == "1"
        # Without the offset: the weighted line through log t1 against log phi.
        line = law["without_offset"]
        assert line["model"] == "A phi^-n" and line["weighted"] and line["points"] == 5, line
        x, y = np.log(law["area_fractions"]), np.log(law["t1"])
        w = np.array(law["t1"]) / np.array(law["t1_std_error"])
        slope, intercept = np.polyfit(x, y, 1, w=w)
        assert math.isclose(line["n"]["value"], -slope, rel_tol=1e-9), (line, slope)
        assert math.isclose(line["A"]["value"], math.exp(intercept), rel_tol=1e-9)

        table = mrfluid(exe, "analyze", *dirs).stdout
        assert "phi = 0.0507" in table and "phi = 0.3054" in table, table
        assert "t1 from mu_eff = A phi^-n + C: A = " in table, table
        assert "    A phi^-n: A = " in table, table

        figures = os.path.join(tmp, "figures")
        p = mrfluid(exe, "plot", *dirs, "--out", figures)
        check_figures(figures, ["mu_eff", "kinetic_energy", "t1"])
        assert "no snapshots" in p.stderr  # synthetic runs have no trajectory.h5


def main():
    mode, exe, arg = sys.argv[1], sys.argv[2], sys.argv[3]
    {"run": check_run, "seed": check_seed}[mode](exe, arg)
    print(f"check_analyze.py {mode}: ok")


if __name__ == "__main__":
    main()
