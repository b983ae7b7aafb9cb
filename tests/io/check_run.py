"""End-to-end tests of `mrfluid run` (ctest runs one mode per test; see CMakeLists.txt).

  check_run.py run MRFLUID CASE     a run into a new directory: every output file, the H5MD
                                    layout of trajectory.h5 (groups, attributes, shapes,
                                    units, increasing time, the last state present),
                                    observables.csv (header first, one row per accepted
                                    step), summary.json, config.toml, mrfluid.log
  check_run.py force MRFLUID CASE   a non-empty directory is refused (exit 2, naming it,
                                    nothing written); --force writes into it; output.every
  check_run.py check MRFLUID CASE   --check validates without running; config and command
                                    line errors exit 2 and leave no directory
  check_run.py si MRFLUID CASE      the same case in SI: times in s (tau from SPEC §4.2),
                                    lengths in m, the same steps as in reduced units
Needs h5py (python3-h5py).
"""
import csv
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
import tomllib

import h5py

HEADER = ("step,t,dt,mu_eff,mu_eff_flux,kinetic_energy,min_gap,lyapunov,gmres_iterations,"
          "gmres_residual,rejected,clusters,mean_cluster,largest_cluster,bond_orientation,"
          "wall_seconds")
RUN_FILES = {"config.toml", "observables.csv", "trajectory.h5", "mrfluid.log", "summary.json"}
MU0 = 4e-7 * math.pi


def mrfluid(exe, *args, expect=0):
    p = subprocess.run([exe, "run", *args], capture_output=True, text=True, timeout=600)
    sys.stderr.write(p.stderr)
    assert p.returncode == expect, f"exit {p.returncode}, expected {expect}: {args}"
    if expect == 2:
        assert p.stderr.startswith("mrfluid: error: "), p.stderr
    return p


def kill_when(cmd, ready, interval=0.02, timeout=300, stderr=subprocess.DEVNULL):
    """Starts `cmd`, polls `ready()` every `interval` seconds and kills the process with
    SIGKILL once it holds (or after `timeout`). Returns whether it was still running when
    the kill came; the process is gone either way."""
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=stderr)
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and p.poll() is None and not ready():
            time.sleep(interval)
        alive = p.poll() is None
        p.send_signal(signal.SIGKILL)
        p.wait()
        return alive
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def text(value):
    """An HDF5 string attribute as str (h5py gives fixed-length strings as bytes)."""
    return value.decode() if isinstance(value, bytes) else str(value)


def read_csv(path):
    with open(path, newline="") as f:
        lines = f.read().splitlines()
    assert lines[0] == HEADER, f"first line is not the header: {lines[0]!r}"
    return list(csv.DictReader(lines))


def check_outputs(out, n_particles, t_end, every=1, time_unit="tau", length_unit="R"):
    """Checks the files of a finished run; returns (summary, rows)."""
    assert set(os.listdir(out)) >= RUN_FILES, sorted(os.listdir(out))
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    accepted = summary["accepted"]
    assert summary["status"] == "completed"
    assert accepted > 0 and summary["rejected"] >= 0
    assert summary["steps"] == accepted + summary["rejected"]
    assert summary["units"]["time"] == time_unit and summary["units"]["length"] == length_unit
    assert summary["observables_units"]["t"] == time_unit
    assert summary["hdf5_version"].count(".") == 2 and summary["mrfluid_version"]
    assert summary["particles"] == n_particles
    assert math.isclose(summary["t"], t_end, rel_tol=1e-9), (summary["t"], t_end)
    assert summary["final"]["mu_eff"] > 1
    work = summary["work"]  # at least the initial solve and one per accepted step
    assert work["solves"] > accepted and work["gmres_iterations"] > 0
    assert 0 < work["seconds"]["total"] <= summary["wall_seconds"]

    rows = read_csv(os.path.join(out, "observables.csv"))
    assert len(rows) == accepted, (len(rows), accepted)  # one row per accepted step
    assert [int(r["step"]) for r in rows] == list(range(1, accepted + 1))
    t = [float(r["t"]) for r in rows]
    assert all(a < b for a, b in zip(t, t[1:])), "t does not increase"
    assert math.isclose(t[-1], t_end, rel_tol=1e-9)
    assert int(rows[-1]["rejected"]) == summary["rejected"]

    with open(os.path.join(out, "config.toml"), "rb") as f:
        config = tomllib.load(f)
    assert config["dynamics"]["t_end"] == summary["config"]["dynamics"]["t_end"]
    with open(os.path.join(out, "mrfluid.log")) as f:
        assert "done:" in f.read()

    with h5py.File(os.path.join(out, "trajectory.h5"), "r") as h5:
        assert list(h5["h5md"].attrs["version"]) == [1, 1]
        assert text(h5["h5md/author"].attrs["name"])
        assert text(h5["h5md/creator"].attrs["name"]) == "mrfluid"
        assert text(h5["h5md/creator"].attrs["version"]) == summary["mrfluid_version"]
        box = h5["particles/all/box"]
        assert box.attrs["dimension"] == 2
        assert [text(b) for b in box.attrs["boundary"]] == ["none", "none"]
        assert box["edges"].shape == (2,)
        frames = 1 + accepted // every + (1 if accepted % every else 0)  # initial + every + last
        for element, shape, unit in (("position", (frames, n_particles, 2), length_unit),
                                     ("dipole", (frames, n_particles, 2), None),
                                     ("chain_id", (frames, n_particles), None)):
            g = h5["particles/all/" + element]
            assert g["value"].shape == shape, (element, g["value"].shape, shape)
            assert g["step"].shape == (frames,) and g["time"].shape == (frames,)
            assert g["step"].dtype == "int64" and g["time"].dtype == "float64"
            assert text(g["time"].attrs["unit"]) == time_unit
            if unit:
                assert text(g["value"].attrs["unit"]) == unit
        position = h5["particles/all/position"]
        assert position["value"].chunks == (1, n_particles, 2)  # a frame per chunk
        steps, times = list(position["step"][:]), list(position["time"][:])
        assert steps[0] == 0 and times[0] == 0
        assert steps[-1] == accepted, "the last state is not in the trajectory"
        assert steps == sorted(set(steps)) and all(a < b for a, b in zip(times, times[1:]))
        assert math.isclose(times[-1], t_end, rel_tol=1e-9)
        mu = h5["observables/mu_eff"]
        assert mu["value"].shape == (accepted,) and list(mu["step"][:]) == list(range(1, accepted + 1))
        assert math.isclose(mu["value"][-1], summary["final"]["mu_eff"], rel_tol=1e-15)
    return summary, rows


def check_run(exe, case):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        mrfluid(exe, case, "--out", out, "--threads", "2")
        check_outputs(out, 4, 2.0)


def check_force(exe, case):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        os.mkdir(out)
        with open(os.path.join(out, "notes.txt"), "w") as f:
            f.write("mine\n")
        p = mrfluid(exe, case, "--out", out, expect=2)
        assert out in p.stderr and "--force" in p.stderr, p.stderr
        assert os.listdir(out) == ["notes.txt"], os.listdir(out)

        # A stale file of an earlier run is removed, other files are kept.
        with open(os.path.join(out, "summary.json"), "w") as f:
            f.write("stale")
        sets = ["--set", "dynamics.t_end=1.0", "--set", "output.every=3"]
        mrfluid(exe, case, "--out", out, "--force", "--threads", "2", *sets)
        check_outputs(out, 4, 1.0, every=3)
        assert os.path.exists(os.path.join(out, "notes.txt"))

        # A file where the directory should be is refused even with --force.
        p = mrfluid(exe, case, "--out", os.path.join(out, "notes.txt"), "--force", expect=2)
        assert "not a directory" in p.stderr


def check_check(exe, case):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        p = mrfluid(exe, "--check", case)
        lines = p.stdout.splitlines()
        assert len(lines) == 1 and lines[0].startswith("ok: ") and "4 particles" in lines[0], lines
        mrfluid(exe, "--check", case, "--out", out)
        assert not os.path.exists(out), "--check created the output directory"

        p = mrfluid(exe, "--check", case, "--set", "dynamics.gap_min=2", expect=2)
        assert "dynamics.gap_min" in p.stderr
        p = mrfluid(exe, case, "--out", out, "--set", "dynamics.t_end=-1", expect=2)
        assert "dynamics.t_end = -1" in p.stderr and p.stdout == ""
        p = mrfluid(exe, "--check", case, "--set", "dynamics.t_end=\"x\"", expect=2)
        with open(os.path.join(tmp, "no_t_end.toml"), "w") as f:
            f.write("[domain]\nsize = [12.0, 12.0]\n[particles]\ncount = 3\n")
        p = mrfluid(exe, os.path.join(tmp, "no_t_end.toml"), "--out", out, expect=2)
        assert "missing required key dynamics.t_end" in p.stderr
        p = mrfluid(exe, case, expect=2)  # no --out
        assert "--out" in p.stderr
        assert not os.path.exists(out), "a failed run left its output directory"


def check_si(exe, case):
    """The tiny case in SI runs the same steps; times come out in s, lengths in m."""
    R, H0, eta, Re = 1.5e-6, 1.33e4, 0.1, 1e-3
    tau = 4 * math.pi * eta / (MU0 * H0 * H0 * math.log(7.4 / Re))
    with open(case, "rb") as f:
        positions = tomllib.load(f)["particles"]["positions"]
    si_positions = "[" + ", ".join(f"[{x * R!r}, {y * R!r}]" for x, y in positions) + "]"
    si_sets = ["units=si", f"particles.radius={R!r}", f"field.H0={H0!r}",
               f"domain.size=[{12 * R!r}, {12 * R!r}]", f"particles.positions={si_positions}",
               f"dynamics.t_end={0.5 * tau!r}"]
    with tempfile.TemporaryDirectory() as tmp:
        reduced, si = os.path.join(tmp, "reduced"), os.path.join(tmp, "si")
        mrfluid(exe, case, "--out", reduced, "--threads", "2", "--set", "dynamics.t_end=0.5")
        args = [x for s in si_sets for x in ("--set", s)]
        mrfluid(exe, case, "--out", si, "--threads", "2", *args)
        _, rows_r = check_outputs(reduced, 4, 0.5)
        summary, rows_s = check_outputs(si, 4, 0.5 * tau, time_unit="s", length_unit="m")
        assert math.isclose(summary["units"]["tau_seconds"], tau, rel_tol=1e-12)
        assert len(rows_r) == len(rows_s), "SI and reduced runs took different steps"
        for a, b in zip(rows_r, rows_s):
            assert math.isclose(float(a["t"]) * tau, float(b["t"]), rel_tol=1e-9)
            assert math.isclose(float(a["min_gap"]) * R, float(b["min_gap"]), rel_tol=1e-6)
        with h5py.File(os.path.join(si, "trajectory.h5"), "r") as h5:
            assert abs(h5["particles/all/box/edges"][0] - 12 * R) < 1e-18
            assert text(h5["particles/all/dipole/value"].attrs["unit"]) == "A m"


if __name__ == "__main__":
    mode, exe, case = sys.argv[1:4]
    {"run": check_run, "force": check_force, "check": check_check, "si": check_si}[mode](exe, case)
    print(f"{mode}: ok")
