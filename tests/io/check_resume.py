"""End-to-end tests of checkpoints, `mrfluid run --resume`, the XDMF sidecar and the 3D
switch (ctest runs one mode per test; see CMakeLists.txt).

  check_resume.py kill MRFLUID CASE      a run killed with SIGKILL at a random moment (seeded)
                                         leaves a trajectory.h5 that h5py reads; --resume,
                                         killed again and resumed again, ends with the same
                                         final positions as an uninterrupted run (exactly:
                                         the densities are restored bitwise and the FMM is
                                         deterministic), observables.csv has steps 1..n once
                                         each and the frames' steps increase strictly
  check_resume.py kill0 MRFLUID CASE     a run killed before its first step (its checkpoint
                                         the one of step 0), resumed: the same steps,
                                         frames and final positions as an uninterrupted
                                         run, the initial frame once; CASE should take
                                         tenths of a second a step (the seed's 10 % case)
  check_resume.py stop MRFLUID CASE      SIGTERM, then SIGINT, mid-run: each time the run stops at
                                         its next step with a checkpoint of it (exit 143, 130),
                                         so nothing is lost: the checkpoint's step is the last
                                         row of observables.csv; --resume ends with the
                                         uninterrupted run's steps and positions, exactly
  check_resume.py tear MRFLUID CASE SHIM  a run killed at each write call of a few frames in turn
                                         (SHIM: tear_writes.c, preloaded), among them the
                                         moments inside a frame's flush where HDF5 leaves a
                                         reference past the file's recorded end: with the
                                         writer's blocks no killed file is unreadable; with
                                         HDF5's own 2 kB blocks some are, and --resume
                                         repairs every one, ending with the uninterrupted
                                         run's steps and positions, exactly
  check_resume.py errors MRFLUID CASE    --resume of no directory, of one without a
                                         checkpoint, with a changed config.toml or with a
                                         case file exits 2 with a clear message and changes
                                         nothing; a finished run's resume says it is complete
  check_resume.py dim3 MRFLUID CASE      output.dimension = 3: positions, dipoles and box
                                         edges with z = 0, box dimension 3, XYZ in the .xmf
  check_resume.py xdmf MRFLUID CASE [PVPYTHON]
                                         trajectory.xmf as XML against the HDF5 file's shapes;
                                         with PVPYTHON, ParaView's XDMF reader opens it and
                                         finds the particles of the last frame
Needs h5py (python3-h5py).
"""
import csv
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import h5py
import numpy as np

from check_run import kill_when, mrfluid, text  # beside this file

# Seconds, not more: a coarse solver (the same numbers are compared whatever the accuracy)
# and the threads of CI; but a fine step, so that the run lasts long enough to be killed
# or stopped in the middle: at the step's default tolerance the four particles take 16
# steps in 50 ms, and the kill came after the end on a loaded machine (165 steps, 0.2 s).
FAST = ["--threads", "2", "--set", "solver.accuracy=1e-2", "--set", "dynamics.tolerance=1e-6"]
# Frames and checkpoints out of step with each other, so that a kill can fall between a
# frame and the next checkpoint.
SETS = ["--set", "dynamics.t_end=1.0", "--set", "output.every=2",
        "--set", "output.checkpoint_every_steps=3"]


def csv_rows(out):
    with open(os.path.join(out, "observables.csv"), newline="") as f:
        return list(csv.DictReader(f))


def accepted_rows(out):
    """Whole rows of observables.csv (a kill may cut the last one short)."""
    with open(os.path.join(out, "observables.csv")) as f:
        text = f.read()
    return text.count("\n") - 1


def check_readable(out):
    """What a kill leaves: trajectory.h5 opens, its elements agree, the steps increase."""
    with h5py.File(os.path.join(out, "trajectory.h5"), "r") as h5:
        position = h5["particles/all/position"]
        steps = list(position["step"][:])
        frames = len(steps)
        assert frames >= 1 and steps[0] == 0, steps
        assert all(a < b for a, b in zip(steps, steps[1:])), steps
        assert position["time"].shape[0] >= frames
        value = position["value"][:frames]  # a frame cut short may have its value only
        assert value.shape[2:] == (2,) and np.isfinite(value).all()
        for element in ("dipole", "chain_id"):
            assert h5[f"particles/all/{element}/value"].shape[0] >= frames
    return steps


def steps_and_positions(out):
    with h5py.File(os.path.join(out, "trajectory.h5"), "r") as h5:
        p = h5["particles/all/position"]
        return list(p["step"][:]), p["value"][:], list(h5["observables/mu_eff/step"][:])


def kill_at_random(exe, args, out, rng, log, span):
    """Starts `mrfluid run args`, waits for a few accepted steps, waits a random moment
    more (up to half of `span`, what the whole run took uninterrupted: machines and
    versions differ in speed) and kills it with SIGKILL. Returns False if the run ended
    first (nothing to kill: the caller retries with other draws), and also if the kill
    came after the run had written its summary, its last act before exiting: that run
    had finished."""
    min_rows = rng.randint(1, 5)
    delay = rng.uniform(0.0, 0.5) * span
    with open(log, "ab") as err:
        p = subprocess.Popen([exe, "run", *args], stdout=subprocess.DEVNULL, stderr=err)
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and p.poll() is None:
            if os.path.exists(os.path.join(out, "observables.csv")) and \
                    accepted_rows(out) >= min_rows:
                break
            time.sleep(0.02)
        time.sleep(delay)
        if p.poll() is not None:
            return False
        p.send_signal(signal.SIGKILL)
        p.wait()
        sys.stderr.write(f"killed after {accepted_rows(out)} rows (+{delay:.2f} s)\n")
        return not os.path.exists(os.path.join(out, "summary.json"))
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def check_kill(exe, case):
    rng = random.Random(20240501)  # seeded: the same kill moments on every run of the test
    with tempfile.TemporaryDirectory() as tmp:
        reference, out = os.path.join(tmp, "reference"), os.path.join(tmp, "killed")
        start = time.monotonic()
        mrfluid(exe, case, "--out", reference, *FAST, *SETS)
        span = time.monotonic() - start
        ref_steps, ref_positions, ref_mu = steps_and_positions(reference)
        ref_rows = csv_rows(reference)

        log = os.path.join(tmp, "stderr.txt")
        for attempt in range(5):  # retry-safe: a draw that comes too late is drawn again
            shutil.rmtree(out, ignore_errors=True)
            if kill_at_random(exe, [case, "--out", out, *FAST, *SETS], out, rng, log, span):
                break
        else:
            raise AssertionError("the run always ended before the kill")
        assert not os.path.exists(os.path.join(out, "summary.json"))
        check_readable(out)

        # Resume, kill the continued run too if it gives the chance, resume again. When
        # the continued run ends before its kill, it has finished the job itself: there is
        # nothing left to resume, and the log below still shows that it continued.
        if kill_at_random(exe, ["--resume", out, "--threads", "2"], out, rng, log, span):
            check_readable(out)
            assert not os.path.exists(os.path.join(out, "summary.json"))
            p = mrfluid(exe, "--resume", out, "--threads", "2")
            assert "continuing from step" in p.stderr, p.stderr

        steps, positions, mu = steps_and_positions(out)
        assert all(a < b for a, b in zip(steps, steps[1:])), steps
        assert steps == ref_steps, (steps, ref_steps)
        # Exact: the continued run takes the same steps with the same numbers.
        assert np.array_equal(positions[-1], ref_positions[-1]), (positions[-1] - ref_positions[-1])
        assert np.array_equal(positions, ref_positions)
        rows = csv_rows(out)
        n = len(ref_rows)
        assert [int(r["step"]) for r in rows] == list(range(1, n + 1)), [r["step"] for r in rows]
        assert mu == list(range(1, n + 1))
        for a, b in zip(rows, ref_rows):
            a.pop("wall_seconds"), b.pop("wall_seconds")
            assert a == b, (a, b)
        with open(os.path.join(out, "summary.json")) as f:
            summary = json.load(f)
        with open(os.path.join(reference, "summary.json")) as f:
            ref_summary = json.load(f)
        for key in ("accepted", "rejected", "steps", "frames", "t"):
            assert summary[key] == ref_summary[key], (key, summary[key], ref_summary[key])
        assert summary["work"]["solves"] > ref_summary["work"]["solves"]  # the restarts' solves
        with open(os.path.join(out, "mrfluid.log")) as f:
            assert "continuing from step" in f.read()
        p = mrfluid(exe, "--resume", out)
        assert "already complete" in p.stdout, p.stdout


def check_kill_before_first_step(exe, case):
    # The seed's 10 % case, coarse and short: its steps take a tenth of a second or more,
    # while the checkpoint of step 0 is watched for every 2 ms.
    sets = [*FAST, "--set", "dynamics.t_end=2e-5", "--set", "output.every=1"]
    with tempfile.TemporaryDirectory() as tmp:
        reference, out = os.path.join(tmp, "reference"), os.path.join(tmp, "killed")
        mrfluid(exe, case, "--out", reference, *sets)
        ref_steps, ref_positions, _ = steps_and_positions(reference)
        assert len(ref_steps) >= 3, ref_steps
        for attempt in range(5):
            shutil.rmtree(out, ignore_errors=True)
            kill_when([exe, "run", case, "--out", out, *sets],
                      lambda: os.path.exists(os.path.join(out, "checkpoint.h5")), interval=0.002)
            if os.path.exists(os.path.join(out, "checkpoint.h5")) and accepted_rows(out) == 0:
                break
        else:
            raise AssertionError("no kill landed between the checkpoint of step 0 and step 1")
        assert check_readable(out) == [0]
        p = mrfluid(exe, "--resume", out, "--threads", "2")
        assert "continuing from step 0" in p.stderr, p.stderr
        steps, positions, _ = steps_and_positions(out)
        assert steps == ref_steps, (steps, ref_steps)
        assert np.array_equal(positions, ref_positions)


def stop_with(exe, args, out, sig, rows=4):
    """Starts `mrfluid run ARGS`, sends `sig` once observables.csv has `rows` rows; returns
    its exit code and stderr, or None if the run finished before the signal could come."""
    p = subprocess.Popen([exe, "run", *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         text=True)
    deadline = time.monotonic() + 300
    csv_file = os.path.join(out, "observables.csv")
    while p.poll() is None and time.monotonic() < deadline and \
            (not os.path.exists(csv_file) or accepted_rows(out) < rows):
        time.sleep(0.01)
    if p.poll() is not None:
        p.communicate()
        return None
    p.send_signal(sig)
    _, err = p.communicate(timeout=300)
    return p.returncode, err


def checkpoint_step(out):
    with h5py.File(os.path.join(out, "checkpoint.h5"), "r") as h5:
        return int(h5.attrs["step"])


def check_stop(exe, case):
    # Checkpoints far apart, so that only the stop's own checkpoint can hold the last step.
    sets = [*FAST, *SETS[:4], "--set", "output.checkpoint_every_steps=1000"]
    with tempfile.TemporaryDirectory() as tmp:
        reference, out = os.path.join(tmp, "reference"), os.path.join(tmp, "stopped")
        mrfluid(exe, case, "--out", reference, *sets)
        ref_steps, ref_positions, _ = steps_and_positions(reference)
        result = stop_with(exe, [case, "--out", out, *sets], out, signal.SIGTERM)
        assert result is not None, "the run ended before the signal"
        code, err = result
        assert code == 128 + signal.SIGTERM, (code, err)
        assert "stopped by SIGTERM at step" in err and "--resume" in err, err
        assert not os.path.exists(os.path.join(out, "summary.json"))
        rows = accepted_rows(out)
        assert rows >= 4 and checkpoint_step(out) == rows, (rows, checkpoint_step(out))
        check_readable(out)
        with open(os.path.join(out, "mrfluid.log")) as f:
            assert "stopped by SIGTERM" in f.read()

        # Again, with Ctrl-C's signal, from the resumed run.
        before = rows
        result = stop_with(exe, ["--resume", out, "--threads", "2"], out, signal.SIGINT,
                           rows=before + 3)
        # The continued run may finish the job itself: before the signal could be sent
        # (None), or between the last check of the file and the signal's arrival, with
        # one step left (exit 0 and its summary; seen on a loaded machine).
        if result is not None and result[0] == 0 and \
                os.path.exists(os.path.join(out, "summary.json")):
            result = None
        if result is not None:
            code, err = result
            assert code == 128 + signal.SIGINT, (code, err)
            assert "stopped by SIGINT" in err, err
            rows = accepted_rows(out)
            assert rows > before and checkpoint_step(out) == rows, (rows, checkpoint_step(out))
            p = mrfluid(exe, "--resume", out, "--threads", "2")
            assert "continuing from step " + str(rows) in p.stderr, p.stderr
        steps, positions, _ = steps_and_positions(out)
        assert steps == ref_steps, (steps, ref_steps)
        assert np.array_equal(positions, ref_positions)
        assert [int(r["step"]) for r in csv_rows(out)] == list(range(1, len(csv_rows(reference)) + 1))


def listing(out):
    return {name: os.path.getmtime(os.path.join(out, name)) for name in os.listdir(out)}


def check_tear(exe, case, shim):
    """A SIGKILL at each write call to trajectory.h5 in a window of a few frames: first with
    the writer's allocation blocks (every killed file must read whole), then with HDF5's
    default 2 kB blocks, where a kill inside a frame's flush leaves the superblock's end of
    allocation behind the frame (h5py: "addr overflow"). Some of those kills must do so,
    and --resume must bring every one to the uninterrupted run's steps and positions."""
    with tempfile.TemporaryDirectory() as tmp:
        reference, out = os.path.join(tmp, "reference"), os.path.join(tmp, "torn")
        counted = os.path.join(tmp, "writes.txt")
        env = dict(os.environ, LD_PRELOAD=shim, TEAR_COUNT=counted)
        p = subprocess.run([exe, "run", case, "--out", reference, *FAST, *SETS], env=env,
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        total = int(open(counted).read().split()[0])
        ref_steps, ref_positions, _ = steps_and_positions(reference)
        first = total // 3  # a few frames in, past the set-up, well before the end
        for blocks, window, torn_wanted in ((None, 30, False), ("2048", 60, True)):
            torn = 0
            for at in range(first, first + window):
                shutil.rmtree(out, ignore_errors=True)
                env = dict(os.environ, LD_PRELOAD=shim, TEAR_AT=str(at))
                env.pop("TEAR_COUNT", None)
                if blocks:
                    env["MRFLUID_HDF5_BLOCK_BYTES"] = blocks
                p = subprocess.run([exe, "run", case, "--out", out, *FAST, *SETS], env=env,
                                   capture_output=True, text=True)
                assert p.returncode == -signal.SIGKILL, (at, p.returncode, p.stderr[-2000:])
                try:
                    check_readable(out)
                except (OSError, KeyError, AssertionError) as e:
                    assert torn_wanted, f"write {at}: the killed trajectory.h5 is unreadable: {e}"
                    torn += 1
                resume_env = dict(os.environ)
                if blocks:
                    resume_env["MRFLUID_HDF5_BLOCK_BYTES"] = blocks
                r = subprocess.run([exe, "run", "--resume", out, "--threads", "2"],
                                   env=resume_env, capture_output=True, text=True)
                assert r.returncode == 0, (at, r.stderr[-3000:])
                steps, positions, _ = steps_and_positions(out)
                assert steps == ref_steps, (at, steps, ref_steps)
                assert np.array_equal(positions, ref_positions), at
            sys.stderr.write(f"blocks {blocks or 'of the writer'}: {window} kills from write "
                             f"{first} of {total}, {torn} left trajectory.h5 unreadable, all "
                             f"resumed\n")
            if torn_wanted:
                assert torn > 0, "no kill tore the file: the test no longer reaches the case"


def check_errors(exe, case):
    with tempfile.TemporaryDirectory() as tmp:
        missing = os.path.join(tmp, "missing")
        p = mrfluid(exe, "--resume", missing, expect=2)
        assert missing in p.stderr and "no such output directory" in p.stderr, p.stderr
        assert not os.path.exists(missing)

        empty = os.path.join(tmp, "empty")
        os.mkdir(empty)
        p = mrfluid(exe, "--resume", empty, expect=2)
        assert "checkpoint.h5" in p.stderr and "nothing to resume" in p.stderr, p.stderr
        assert os.listdir(empty) == []

        p = mrfluid(exe, case, "--resume", empty, expect=2)  # a case too: which one?
        assert "--resume" in p.stderr, p.stderr
        p = mrfluid(exe, expect=2)  # neither a case nor --resume
        assert "case file is required" in p.stderr, p.stderr

        out = os.path.join(tmp, "out")
        mrfluid(exe, case, "--out", out, *FAST, "--set", "dynamics.t_end=0.05")
        p = mrfluid(exe, "--resume", out)
        assert "already complete" in p.stdout, p.stdout

        # A checkpoint that is not one; a config.toml that is not the run's.
        before = listing(out)
        os.remove(os.path.join(out, "summary.json"))
        with open(os.path.join(out, "config.toml"), "a") as f:
            f.write("# edited\n")
        p = mrfluid(exe, "--resume", out, expect=2)
        assert "config.toml" in p.stderr and "not the configuration" in p.stderr, p.stderr
        with open(os.path.join(out, "checkpoint.h5"), "wb") as f:
            f.write(b"not HDF5")
        p = mrfluid(exe, "--resume", out, expect=2)
        assert "checkpoint.h5" in p.stderr and "not a readable checkpoint" in p.stderr, p.stderr
        after = listing(out)
        for name in ("observables.csv", "trajectory.h5", "mrfluid.log", "trajectory.xmf"):
            assert after[name] == before[name], f"{name} changed by a refused resume"


def check_dim3(exe, case):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        p = mrfluid(exe, case, "--out", out, "--set", "output.dimension=4", expect=2)
        assert "output.dimension = 4" in p.stderr and "2 or 3" in p.stderr, p.stderr
        mrfluid(exe, case, "--out", out, *FAST, "--set", "dynamics.t_end=0.05",
                "--set", "output.dimension=3")
        flat = os.path.join(tmp, "flat")
        mrfluid(exe, case, "--out", flat, *FAST, "--set", "dynamics.t_end=0.05")
        with h5py.File(os.path.join(out, "trajectory.h5"), "r") as h5, \
                h5py.File(os.path.join(flat, "trajectory.h5"), "r") as h5_2d:
            box = h5["particles/all/box"]
            assert box.attrs["dimension"] == 3
            assert [text(b) for b in box.attrs["boundary"]] == ["none"] * 3
            assert list(box["edges"][:]) == [12.0, 12.0, 0.0]
            for element in ("position", "dipole"):
                v = h5[f"particles/all/{element}/value"][:]
                v2 = h5_2d[f"particles/all/{element}/value"][:]
                assert v.shape == v2.shape[:2] + (3,), (v.shape, v2.shape)
                assert (v[:, :, 2] == 0).all() and np.array_equal(v[:, :, :2], v2)
        geometry = ET.parse(os.path.join(out, "trajectory.xmf")).find(".//Geometry")
        assert geometry.get("GeometryType") == "XYZ"


def check_xdmf(exe, case, pvpython=None):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        mrfluid(exe, case, "--out", out, *FAST, "--set", "dynamics.t_end=0.05")
        xmf = os.path.join(out, "trajectory.xmf")
        with h5py.File(os.path.join(out, "trajectory.h5"), "r") as h5:
            steps = h5["particles/all/position/step"][:]
            times = h5["particles/all/position/time"][:]
            last = h5["particles/all/position/value"][-1]
            dipoles = h5["particles/all/dipole/value"][-1]
            chains = h5["particles/all/chain_id/value"][-1]
        grids = ET.parse(xmf).getroot().findall("./Domain/Grid/Grid")
        assert len(grids) == len(steps) > 1, (len(grids), len(steps))
        assert [float(g.find("Time").get("Value")) for g in grids] == list(times)
        for f, g in enumerate(grids):
            assert g.find("Topology").get("TopologyType") == "Polyvertex"
            assert g.find("Topology").get("NumberOfElements") == "4"
            assert g.find("Geometry").get("GeometryType") == "XY"
            slab = g.find("Geometry/DataItem")
            start, source = slab.findall("DataItem")
            assert start.text.split()[:3] == [str(f), "0", "0"]
            assert source.text == "trajectory.h5:/particles/all/position/value"
            assert source.get("Dimensions") == f"{len(steps)} 4 2"
            names = [a.get("Name") for a in g.findall("Attribute")]
            assert names == ["dipole", "chain_id"], names
        if not pvpython:
            return
        # ParaView's XDMF reader (the classic one, "XDMF Reader" in the GUI) at the last time.
        script = os.path.join(tmp, "read.py")
        with open(script, "w") as f:
            f.write("import json, sys\n"
                    "from paraview.simple import XDMFReader\n"
                    "from paraview import servermanager\n"
                    "from vtk.numpy_interface import dataset_adapter as dsa\n"
                    "r = XDMFReader(FileNames=[sys.argv[1]])\n"
                    "times = list(r.TimestepValues)\n"
                    "r.UpdatePipeline(times[-1])\n"
                    "data = servermanager.Fetch(r)\n"
                    "block = data.GetBlock(0) if data.IsA('vtkMultiBlockDataSet') else data\n"
                    "d = dsa.WrapDataObject(block)\n"
                    "print(json.dumps({'times': times, 'points': block.GetNumberOfPoints(),\n"
                    "  'xyz': d.Points.tolist(), 'dipole': d.PointData['dipole'].tolist(),\n"
                    "  'chain_id': d.PointData['chain_id'].tolist()}))\n")
        env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
        env.pop("DISPLAY", None)
        p = subprocess.run([pvpython, "--force-offscreen-rendering", script, xmf],
                           capture_output=True, text=True, timeout=300, env=env)
        sys.stderr.write(p.stderr)
        assert p.returncode == 0, f"pvpython failed: {p.returncode}"
        result = json.loads(p.stdout.strip().splitlines()[-1])
        assert result["points"] == 4, result["points"]  # the particles of the last frame
        assert np.allclose(result["times"], times, rtol=0, atol=0)
        xyz = np.array(result["xyz"])
        assert np.array_equal(xyz[:, :2], last) and (xyz[:, 2] == 0).all()
        assert np.array_equal(np.array(result["dipole"])[:, :2], dipoles)
        assert list(result["chain_id"]) == list(chains)


if __name__ == "__main__":
    mode, exe, case = sys.argv[1:4]
    extra = sys.argv[4:]
    {"kill": check_kill, "kill0": check_kill_before_first_step, "errors": check_errors,
     "stop": check_stop, "tear": check_tear,
     "dim3": check_dim3,
     "xdmf": check_xdmf}[mode](exe, case, *extra)
    print(f"{mode}: ok")
