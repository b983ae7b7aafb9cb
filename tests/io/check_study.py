"""End-to-end tests of `mrfluid study` (ctest runs one mode per test; see CMakeLists.txt).

  check_study.py run MRFLUID STUDY      the --quick study with --threads 2: every run
                                        directory holds a complete `mrfluid run` output
                                        (check_run.check_outputs), study.json and study.md
                                        have their fields and the seed's values, figures/;
                                        a second invocation skips every run and gives the
                                        same results; the same study with --threads 1,
                                        killed (SIGKILL) after a few steps and continued by
                                        a second invocation, ends with exactly the positions
                                        of the first; a run of another configuration in the
                                        directory is refused (exit 2) unless --force
  check_study.py errors MRFLUID STUDY   bad study files and command lines: exit 2, the
                                        file:line and key named, nothing written
  check_study.py vary MRFLUID STUDY     a study that varies one key ([vary]; the --quick
                                        variant of examples/gap-study.toml): a run per case,
                                        value and seed with that value in its config, the
                                        power laws per value, mu_eff at t_end against the
                                        values and its figure, --only of one case's
                                        value, --check
Needs h5py (python3-h5py).
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib

import h5py
import numpy as np

from check_run import check_outputs, kill_when  # beside this file

SEED_T1 = {0.10: 0.025, 0.20: 0.0057, 0.30: 0.0025}  # SPEC §6, for the quick cases
VARYING = {"wall_seconds", "runs_started"}  # what may differ between invocations


def study(exe, *args, expect=0, timeout=600):
    start = time.monotonic()
    p = subprocess.run([exe, "study", *args], capture_output=True, text=True, timeout=timeout)
    sys.stderr.write(p.stderr)
    assert p.returncode == expect, f"exit {p.returncode}, expected {expect}: {args}"
    if expect == 2:
        assert p.stderr.startswith("mrfluid: error: "), p.stderr
    return p, time.monotonic() - start


def load(path):
    with open(path) as f:
        return json.load(f)


def results(out):
    """study.json without the fields that depend on the invocation."""
    j = load(os.path.join(out, "study.json"))
    return {k: v for k, v in j.items() if k not in VARYING}


def final_positions(run_dir):
    with h5py.File(os.path.join(run_dir, "trajectory.h5"), "r") as h5:
        p = h5["particles/all/position"]
        return list(p["step"][:]), p["value"][-1]


def check_study_outputs(out, plan):
    names = [f"{c[:-5]}-s{s}" for c in plan["cases"] for s in plan["seeds"]]
    j = load(os.path.join(out, "study.json"))
    assert j["quick"] is True and j["seeds"] == plan["seeds"] and j["scale"] == plan["scale"]
    assert j["overrides"] == plan["set"] and j["time_unit"] == "s"
    assert [r["name"] for r in j["runs"]] == names
    assert [c["name"] for c in j["cases"]] == [c[:-5] for c in plan["cases"]]
    for run in j["runs"]:
        d = os.path.join(out, run["name"])
        with open(os.path.join(d, "config.toml"), "rb") as f:
            config = tomllib.load(f)
        seed = int(run["name"].rsplit("-s", 1)[1])
        assert config["particles"]["seed"] == seed, config["particles"]
        assert config["solver"]["accuracy"] == 1e-2
        check_outputs(d, run["particles"], config["dynamics"]["t_end"], every=5,
                      time_unit="s", length_unit="m")
    phis = []
    for c in j["cases"]:
        runs = [r for r in j["runs"] if r["name"] in c["runs"]]
        assert len(runs) == len(plan["seeds"]) and c["particles"] == runs[0]["particles"]
        phis.append(c["area_fraction"])
        nominal = min(SEED_T1, key=lambda f: abs(f - c["area_fraction"]))
        assert abs(nominal - c["area_fraction"]) < 0.01, c["area_fraction"]  # the scale keeps phi
        assert c["seed"]["t1"] == SEED_T1[nominal]
        for o in ("mu_eff", "kinetic_energy"):
            f = c[o]
            assert f["of"] == len(runs) and f["converged"] == len(f["runs"])
            t1 = [r["fits"][o]["t1"]["value"] for r in runs if r["fits"][o].get("converged")]
            assert f["t1"]["values"] == t1
            if t1:
                assert abs(f["t1"]["mean"] - sum(t1) / len(t1)) <= 1e-12 * abs(f["t1"]["mean"])
            if len(t1) > 1:
                assert abs(f["t1"]["std_dev"] - float(np.std(t1, ddof=1))) <= 1e-9 * max(t1)
        final = [load(os.path.join(out, r["name"], "summary.json"))["final"]["mu_eff"]
                 for r in runs]
        assert c["mu_eff_final"]["values"] == final
    assert phis == sorted(phis) and len(set(phis)) == 3
    for o, n in (("mu_eff", 0.95), ("kinetic_energy", 1.1)):
        law = j["power_law"][o]
        assert law["seed"]["n"] == n and law["model"] == "A phi^-n + C"
        assert "n" in law or "error" in law, law
        line = law["without_offset"]
        assert line["model"] == "A phi^-n" and ("n" in line or "error" in line), line
    # The seed's line, through its five t1 of mu_eff (SPEC §6), fitted independently.
    seed_t1 = {0.05: 0.055, 0.10: 0.025, 0.15: 0.0099, 0.20: 0.0057, 0.30: 0.0025}
    slope, _ = np.polyfit(np.log(list(seed_t1)), np.log(list(seed_t1.values())), 1)
    seed_line = j["power_law"]["mu_eff"]["without_offset"]["seed"]
    assert abs(seed_line["n"] + slope) < 1e-9, (seed_line, slope)
    assert "seed" not in j["power_law"]["kinetic_energy"]["without_offset"]
    with open(os.path.join(out, "study.md")) as f:
        md = f.read()
    for text in ("| case | φ | N | fits | A | t1 (s) | C | μ_eff at t_end | seed A | seed t1 (s) "
                 "| seed C |",
                 "| 0.95 |", "| 1.1 |", "--quick", "not the seed's experiment",
                 "| seed-30-s2 |", "## t1 = A φ^(−n) without the offset: a line in log–log",
                 "## Where the time went", "| all runs |"):
        assert text in md, text
    # Where the time went: every run's timers as shares of its wall time, read from its
    # summary.json, the shares (rest included) summing to 100 %.
    for r in j["runs"]:
        summary = load(os.path.join(out, r["name"], "summary.json"))
        assert r["work"] == summary["work"] and r["accepted"] == summary["accepted"]
        line = next(l for l in md.splitlines() if l.startswith("| " + r["name"] + " |")
                    and "%" in l)
        shares = [float(c.strip().rstrip("%")) for c in line.split("|")[6:-1]]
        assert len(shares) == 6 and abs(sum(shares) - 100) < 0.5, line
    return j


def most_rows(out):
    most = 0
    for d in (os.listdir(out) if os.path.isdir(out) else []):
        csv = os.path.join(out, d, "observables.csv")
        if os.path.exists(csv):
            with open(csv) as f:
                most = max(most, f.read().count("\n") - 1)
    return most


def kill_early(exe, args, out):
    """Starts the study and SIGKILLs it once some run has a few rows of observables."""
    assert kill_when([exe, "study", *args], lambda: most_rows(out) >= 6), \
        "the study ended before it could be killed"
    done = [d for d in os.listdir(out) if os.path.exists(os.path.join(out, d, "summary.json"))]
    assert len(done) < 6, "every run had finished: nothing was cut short"


def stop_early(exe, args, out):
    """Continues the study and sends SIGTERM once some run has three rows more: it exits
    143, every run not finished stopped at a step with a checkpoint of that step (the last
    row of its observables.csv), and no tables were written."""
    start = most_rows(out)
    tables = os.path.getmtime(os.path.join(out, "study.json")) \
        if os.path.exists(os.path.join(out, "study.json")) else None
    p = subprocess.Popen([exe, "study", *args], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while p.poll() is None and time.monotonic() < deadline and most_rows(out) < start + 3:
        time.sleep(0.01)
    assert p.poll() is None, "the study ended before it could be stopped"
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 128 + signal.SIGTERM, (p.returncode, err)
    assert "stopped by SIGTERM" in err and "the same command continues them" in err, err
    stopped = 0
    for d in sorted(os.listdir(out)):
        run = os.path.join(out, d)
        if not os.path.isdir(run) or os.path.exists(os.path.join(run, "summary.json")):
            continue
        with open(os.path.join(run, "observables.csv")) as f:
            rows = f.read().count("\n") - 1
        with h5py.File(os.path.join(run, "checkpoint.h5"), "r") as h5:
            assert int(h5.attrs["step"]) == rows, (d, int(h5.attrs["step"]), rows)
        stopped += 1
    assert stopped > 0, "every run had finished: nothing was stopped"
    now = os.path.getmtime(os.path.join(out, "study.json")) \
        if os.path.exists(os.path.join(out, "study.json")) else None
    assert now == tables, "a stopped study wrote its tables"


def check_run(exe, study_file):
    with open(study_file, "rb") as f:
        plan = tomllib.load(f)["quick"]
    tmp = tempfile.mkdtemp(prefix="mrfluid-study-")
    try:
        a = os.path.join(tmp, "a")
        _, first = study(exe, study_file, "--quick", "--out", a, "--threads", "2")
        check_study_outputs(a, plan)
        for fig in ("mu_eff.png", "kinetic_energy.svg", "t1.png", "snapshots-seed-10-s1.png"):
            assert os.path.getsize(os.path.join(a, "figures", fig)) > 0, fig
        before = results(a)

        # Again: every run finished, so nothing runs; the results are the same.
        p, second = study(exe, study_file, "--quick", "--out", a, "--threads", "2",
                          "--no-figures")
        assert "6 finished already" in p.stderr, p.stderr
        assert load(os.path.join(a, "study.json"))["runs_started"] == 0
        assert results(a) == before
        assert second < first / 2 + 1, (first, second)

        # --only: the runs named, and a case's runs, start; the others are held back, left
        # as they are and out of the tables, and the chosen ones end as in the whole study.
        # A later --only skips the finished runs and tables them with its own.
        c = os.path.join(tmp, "c")
        p, _ = study(exe, study_file, "--quick", "--out", c, "--threads", "2", "--no-figures",
                     "--only", "seed-10-s1,seed-20")
        assert "3 to run, 0 finished already, 3 held back (--only)" in p.stderr, p.stderr
        chosen = ["seed-10-s1", "seed-20-s1", "seed-20-s2"]
        assert sorted(os.listdir(c)) == chosen + ["study.json", "study.log", "study.md"]
        j = load(os.path.join(c, "study.json"))
        assert [r["name"] for r in j["runs"]] == chosen and j["runs_held"] == 3
        assert [x["name"] for x in j["cases"]] == ["seed-10", "seed-20"]
        p, _ = study(exe, study_file, "--quick", "--out", c, "--threads", "2", "--no-figures",
                     "--only", "seed-30-s2")
        assert "1 to run, 3 finished already, 2 held back (--only)" in p.stderr, p.stderr
        chosen.append("seed-30-s2")
        assert [r["name"] for r in load(os.path.join(c, "study.json"))["runs"]] == chosen
        for name in chosen:
            assert np.array_equal(final_positions(os.path.join(a, name))[1],
                                  final_positions(os.path.join(c, name))[1]), name

        # --threads 1, killed and continued: the positions of the uninterrupted --threads 2
        # study exactly (the FMM and the dynamics do not depend on the thread count).
        b = os.path.join(tmp, "b")
        args = [study_file, "--quick", "--out", b, "--threads", "1", "--no-figures"]
        kill_early(exe, args, b)
        stop_early(exe, args, b)
        p, _ = study(exe, *args)
        assert "continuing from its checkpoint" in p.stderr, p.stderr
        check_study_outputs(b, plan)
        for run in before["runs"]:
            steps_a, pos_a = final_positions(os.path.join(a, run["name"]))
            steps_b, pos_b = final_positions(os.path.join(b, run["name"]))
            assert steps_a == steps_b, run["name"]
            assert np.array_equal(pos_a, pos_b), (run["name"], np.abs(pos_a - pos_b).max())
        assert results(b)["cases"] == before["cases"]

        # Another configuration in the same directories: refused, nothing changed; --force
        # starts those runs over.
        other = ["--set", "dynamics.t_end=0.0008"]
        p, _ = study(exe, study_file, "--quick", "--out", a, *other, "--no-figures", expect=2)
        assert "seed-10-s1" in p.stderr and "--force" in p.stderr, p.stderr
        assert results(a) == before
    finally:
        shutil.rmtree(tmp)


BAD = [  # (study file text, what the message must name)
    ('cases = ["seed-10.toml"]\nseedz = [1]\n', ["study.toml:2:1", "seedz"]),
    ('cases = ["seed-10.toml"]\nseeds = [1, -2]\n', ["study.toml:2:13", "seeds", ">= 0"]),
    ('cases = ["seed-10.toml"]\nseeds = [1, 1]\n', ["study.toml:2:13", "twice"]),
    ('cases = ["seed-99.toml"]\n', ["study.toml:1:10", "cases", "no such case file"]),
    ('seeds = [1]\n', ["study.toml", "cases: required"]),
    ('cases = "seed-10.toml"\n', ["study.toml:1:9", "cases", "list"]),
    ('cases = ["seed-10.toml"]\nset = ["solver.acuracy=1e-3"]\n',
     ["study.toml:2:8", "solver.acuracy", "did you mean solver.accuracy"]),
    ('cases = ["seed-10.toml"]\nset = ["particles.seed=3"]\n', ["study.toml:2:8", "seeds"]),
    ('cases = ["seed-10.toml"]\n[quick]\nscale = 2.0\n', ["study.toml:3:9", "quick.scale"]),
    ('cases = ["seed-10.toml"]\n[quick]\nparticles = 3\n', ["study.toml:3:1", "quick.particles"]),
    ('cases = ["seed-10.toml"]\nset = ["solver.accuracy=2.0"]\n',
     ["study.toml:1:10", "seed-10.toml", "solver.accuracy"]),
    ('cases = ["seed-10.toml"\n', ["study.toml:", "TOML syntax error"]),
    ('cases = ["seed-10.toml"]\n[vary]\nkey = "dynamics.gap_mn"\nvalues = [1e-7]\n',
     ["study.toml:4:11", "dynamics.gap_mn", "did you mean dynamics.gap_min"]),
    ('cases = ["seed-10.toml"]\n[vary]\nvalues = [1e-7]\n', ["study.toml:2:1", "vary.key"]),
    ('cases = ["seed-10.toml"]\n[vary]\nkey = "dynamics.gap_min"\nvalues = []\n',
     ["study.toml:4:10", "vary.values", "non-empty"]),
    ('cases = ["seed-10.toml"]\n[vary]\nkey = "dynamics.gap_min"\nvalues = [1e-7, 1e-7]\n',
     ["study.toml:4:17", "twice"]),
    ('cases = ["seed-10.toml"]\n[vary]\nkey = "dynamics.gap_min"\nvalues = [1e-7, 2e-7]\n'
     'names = ["a"]\n', ["study.toml:5:9", "one name per value"]),
    ('cases = ["seed-10.toml"]\n[vary]\nkey = "dynamics.gap_min"\nvalues = [1e-7]\n'
     'names = ["a/b"]\n', ["study.toml:5:10", "vary.names", "directory"]),
    ('cases = ["seed-10.toml"]\n[vary]\nkey = "particles.seed"\nvalues = [1, 2]\n',
     ["study.toml:3:7", "seeds"]),
    ('cases = ["seed-10.toml"]\n[vary]\nkey = "dynamics.gap_min"\nvalues = [-1.0]\n',
     ["study.toml:1:10", "dynamics.gap_min = -1.0"]),
    ('cases = ["seed-10.toml"]\n[vary]\nkey = "dynamics.gap_min"\nvalues = [[1, 2]]\n',
     ["study.toml:4:11", "a number, a boolean or a string"]),
    ('cases = ["seed-10.toml"]\n[quick.vary]\nkey = "dynamics.gap_min"\nvalues = [1e-7]\n'
     'labels = ["a"]\n', ["study.toml:5:1", "quick.vary.labels"]),
]


def check_errors(exe, study_file):
    tmp = tempfile.mkdtemp(prefix="mrfluid-study-errors-")
    try:
        examples = os.path.dirname(os.path.abspath(study_file))
        shutil.copy(os.path.join(examples, "seed-10.toml"), tmp)
        bad = os.path.join(tmp, "study.toml")
        out = os.path.join(tmp, "out")
        for text, named in BAD:
            with open(bad, "w") as f:
                f.write(text)
            p, _ = study(exe, bad, "--out", out, expect=2)
            for word in named:
                assert word in p.stderr, (text, word, p.stderr)
            assert not os.path.exists(out), text
        # The command line: --set of the seed, a bad --set, a missing study file.
        p, _ = study(exe, study_file, "--out", out, "--set", "particles.seed=4", expect=2)
        assert "particles.seed" in p.stderr
        p, _ = study(exe, study_file, "--quick", "--out", out, "--set", "dynamics.t_end=-1",
                     expect=2)
        assert "dynamics.t_end" in p.stderr and "seed-study.toml" in p.stderr, p.stderr
        p, _ = study(exe, study_file, "--quick", "--out", out, "--only", "seed-99", expect=2)
        assert "--only seed-99" in p.stderr and "seed-10-s1" in p.stderr, p.stderr
        study(exe, os.path.join(tmp, "absent.toml"), "--out", out, expect=2)
        p, _ = study(exe, study_file, expect=2)
        assert "--out DIR is required (or --check)" in p.stderr, p.stderr
        assert not os.path.exists(out)
        # An --out that holds something else is not written into without --force.
        os.mkdir(out)
        with open(os.path.join(out, "notes.txt"), "w") as f:
            f.write("mine\n")
        p, _ = study(exe, study_file, "--quick", "--out", out, expect=2)
        assert out in p.stderr and "--force" in p.stderr, p.stderr
        assert os.listdir(out) == ["notes.txt"]
        check_mixed_units(exe, tmp)
    finally:
        shutil.rmtree(tmp)


TINY_SI = """units = "si"
[domain]
kind = "box"
size = [1.8e-5, 1.8e-5]
[field]
H0 = 1.33e4
[particles]
radius = 1.5e-6
mu_r = 100.0
positions = [[6.0e-6, 6.0e-6], [1.2e-5, 6.75e-6], [6.75e-6, 1.2e-5], [1.2e-5, 1.2e-5]]
[dynamics]
t_end = 3.0e-4
"""


def check_mixed_units(exe, tmp):
    """Cases in reduced units and in SI: the runs and tables, but no law across them."""
    data = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
    with open(os.path.join(data, "tiny_run.toml")) as f:
        reduced = f.read().replace("t_end = 2.0", "t_end = 0.5")
    for name, text in (("tiny-r.toml", reduced), ("tiny-si.toml", TINY_SI)):
        with open(os.path.join(tmp, name), "w") as f:
            f.write(text)
    mixed = os.path.join(tmp, "mixed.toml")
    with open(mixed, "w") as f:
        f.write('cases = ["tiny-r.toml", "tiny-si.toml"]\nseeds = [1]\n')
    out = os.path.join(tmp, "mixed")
    study(exe, mixed, "--out", out, "--no-figures", "--threads", "1")
    j = load(os.path.join(out, "study.json"))
    assert j["time_unit"] == "mixed", j["time_unit"]
    for o in ("mu_eff", "kinetic_energy"):
        law = j["power_law"][o]
        assert "different units" in law["error"] and "seed" in law, law
        assert "different units" in law["without_offset"]["error"], law
    with open(os.path.join(out, "study.md")) as f:
        assert f.read().count("different units") == 4


def check_vary(exe, study_file):
    """The --quick variant of a study with [quick.vary]: every case at every value."""
    with open(study_file, "rb") as f:
        top = tomllib.load(f)
    plan = top["quick"]
    vary = plan["vary"]
    seeds = plan.get("seeds", top.get("seeds", [1]))
    cases = [c[:-5] for c in plan["cases"]]
    groups = [f"{c}-{n}" for c in cases for n in vary["names"]]
    names = [f"{g}-s{s}" for g in groups for s in seeds]
    tmp = tempfile.mkdtemp(prefix="mrfluid-study-vary-")
    try:
        a = os.path.join(tmp, "a")
        # --check: the plan, one line per run, and nothing written.
        p, _ = study(exe, study_file, "--quick", "--check")
        lines = p.stdout.splitlines()
        assert lines[0].endswith(f": {len(names)} runs ({len(cases)} cases x "
                                 f"{len(vary['values'])} values of {vary['key']} x "
                                 f"{len(seeds)} seeds)"), lines[0]
        assert [l.split(":")[0].strip() for l in lines[1:]] == names, lines
        assert all(": to run; " in l for l in lines[1:]), lines
        p, _ = study(exe, study_file, "--quick", "--check", "--out", a)
        assert all(": start; " in l for l in p.stdout.splitlines()[1:]), p.stdout
        assert not os.path.exists(a)
        p, _ = study(exe, study_file, "--quick", "--out", a, "--threads", "2")
        assert f"x {len(vary['values'])} values of {vary['key']} x" in p.stderr, p.stderr
        for fig in ("mu_eff_against.png", "mu_eff_against.svg", "t1.png"):
            assert os.path.getsize(os.path.join(a, "figures", fig)) > 0, fig
        j = load(os.path.join(a, "study.json"))
        assert [r["name"] for r in j["runs"]] == names, [r["name"] for r in j["runs"]]
        assert [c["name"] for c in j["cases"]] == groups
        section, key = vary["key"].split(".")
        finals = {}
        for run in j["runs"]:
            d = os.path.join(a, run["name"])
            with open(os.path.join(d, "config.toml"), "rb") as f:
                config = tomllib.load(f)
            tag = run["name"].rsplit("-s", 1)[0]
            value = vary["values"][vary["names"].index(tag.split("-", 2)[2])]
            assert config[section][key] == value, (run["name"], config[section][key], value)
            assert config["particles"]["seed"] == int(run["name"].rsplit("-s", 1)[1])
            check_outputs(d, run["particles"], config["dynamics"]["t_end"], every=5,
                          time_unit="s", length_unit="m")
            finals[run["name"]] = load(os.path.join(d, "summary.json"))["final"]["mu_eff"]
        assert j["vary"]["key"] == vary["key"] and j["vary"]["tags"] == vary["names"]
        assert [float(v) for v in j["vary"]["values"]] == vary["values"], j["vary"]
        for c in j["cases"]:
            assert c["case"] in cases and float(c["variant"]) in vary["values"], c
        # A power law across the fractions at each value, over that value's cases only.
        by_value = j["power_law_by_value"]
        assert [law["value"] for law in by_value] == j["vary"]["values"]
        assert j["power_law"] == by_value[0]
        for law in by_value:
            mine = [c["name"] for c in j["cases"] if c["variant"] == law["value"]]
            for o in ("mu_eff", "kinetic_energy"):
                assert set(law[o]["cases"]) <= set(mine), (law[o]["cases"], mine)
        # mu_eff at t_end per case against the values: the runs' own finals.
        against = j["mu_eff_against"]
        assert [row["case"] for row in against["cases"]] == cases
        for row in against["cases"]:
            for value, tag in zip(j["vary"]["values"], vary["names"]):
                mine = [finals[f"{row['case']}-{tag}-s{s}"] for s in seeds]
                assert row["mu_eff_final"][value]["values"] == mine, (row, mine)
        with open(os.path.join(a, "study.md")) as f:
            md = f.read()
        header = "| case | φ |" + "".join(f" {t} ({v}) |" for t, v in
                                           zip(vary["names"], j["vary"]["values"]))
        assert f"## μ_eff at t_end against {vary['key']}" in md and header in md, md
        for row in against["cases"]:
            cells = [row["mu_eff_final"][v]["mean"] for v in j["vary"]["values"]]
            line = next(l for l in md.splitlines() if l.startswith(f"| {row['case']} | ")
                        and l.count("|") == len(cells) + 3)
            got = [float(x.split("±")[0]) for x in line.split("|")[3:-1]]
            assert all(abs(g - c) <= 5e-4 * abs(c) for g, c in zip(got, cells)), (line, cells)
        assert f"| μ_eff ({vary['key']} = {j['vary']['values'][0]}) |" in md

        # Again: nothing to run. --only one case's value (<case>-<name>) runs just its seeds.
        p, _ = study(exe, study_file, "--quick", "--check", "--out", a)
        assert all(l.endswith(": finished") for l in p.stdout.splitlines()[1:]), p.stdout
        p, _ = study(exe, study_file, "--quick", "--out", a, "--threads", "2", "--no-figures")
        assert f"{len(names)} finished already" in p.stderr, p.stderr
        c = os.path.join(tmp, "c")
        p, _ = study(exe, study_file, "--quick", "--out", c, "--threads", "2", "--no-figures",
                     "--only", groups[-1])
        assert f"{len(seeds)} to run, 0 finished already, {len(names) - len(seeds)} held back" \
            in p.stderr, p.stderr
        assert [r["name"] for r in load(os.path.join(c, "study.json"))["runs"]] == \
            [f"{groups[-1]}-s{s}" for s in seeds]
        for s in seeds:
            name = f"{groups[-1]}-s{s}"
            assert np.array_equal(final_positions(os.path.join(a, name))[1],
                                  final_positions(os.path.join(c, name))[1]), name
    finally:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    mode, exe, study_file = sys.argv[1:4]
    {"run": check_run, "errors": check_errors, "vary": check_vary}[mode](exe, study_file)
    print(f"check_study {mode}: ok")
