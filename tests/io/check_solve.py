"""End-to-end tests of `mrfluid solve` (ctest runs one mode per test; see CMakeLists.txt).

  check_solve.py json MRFLUID CASE   --json prints one JSON object with every key, forces
                                     that obey Newton's third law, and SI results that
                                     are the reduced ones times the units of SPEC §4.2
  check_solve.py summary MRFLUID CASE   without --json: a readable summary, exit 0
  check_solve.py bad MRFLUID CASE [ARGS...]   a config error: exit 2, nothing on stdout,
                                     "mrfluid: error: " on stderr
"""
import json
import math
import subprocess
import sys

KEYS = {"unknowns", "gmres_iterations", "residual", "converged", "mu_eff", "mu_eff_flux",
        "forces", "forces_stress", "dipoles", "nodes_per_particle", "error_estimate",
        "times", "units"}
MU0 = 4e-7 * math.pi


def run(exe, *args):
    p = subprocess.run([exe, "solve", *args], capture_output=True, text=True, timeout=300)
    sys.stderr.write(p.stderr)
    return p


def solve_json(exe, case, *sets):
    args = [case, "--json", "--threads", "2"]
    for s in sets:
        args += ["--set", s]
    p = run(exe, *args)
    assert p.returncode == 0, f"exit {p.returncode}"
    lines = p.stdout.splitlines()
    assert len(lines) == 1, f"expected one line of JSON, got {len(lines)}"
    out = json.loads(lines[0])
    assert set(out) == KEYS, f"keys differ: {sorted(set(out) ^ KEYS)}"
    return out


def close(a, b, rel):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def check_json(exe, case):
    r = solve_json(exe, case)
    n = 2
    assert r["converged"] is True
    assert r["unknowns"] > 0 and r["gmres_iterations"] > 0
    assert r["mu_eff"] is None and r["mu_eff_flux"] is None  # free space
    for key in ("forces", "forces_stress", "dipoles"):
        assert len(r[key]) == n and all(len(v) == 2 for v in r[key]), key
    assert len(r["nodes_per_particle"]) == n
    assert r["units"] == {"system": "reduced", "length": "R", "force": "mu0 H0^2 R",
                          "dipole": "H0 R^2"}
    assert {"discretize", "fmm_setup", "near_field", "preconditioner", "gmres", "matvec", "block_solves",
            "observables", "total"} <= set(r["times"])
    # Two particles side by side across the field repel (particle 0 is on the left),
    # with equal and opposite forces.
    (f0x, f0y), (f1x, f1y) = r["forces"]
    assert f0x < 0 < f1x, r["forces"]
    assert abs(f0x + f1x) <= 1e-4 * abs(f0x) and abs(f0y + f1y) <= 1e-4 * abs(f0x), r["forces"]

    # The same problem given in SI: R = 1.5 um, H0 = 1.33e4 A/m, centres 2.5 R apart.
    R, H0 = 1.5e-6, 1.33e4
    s = solve_json(exe, case, "units=si", f"particles.radius={R}", f"field.H0={H0}",
                   f"particles.positions=[[0.0, 0.0], [{2.5 * R}, 0.0]]")
    assert s["units"] == {"system": "si", "length": "m", "force": "N/m", "dipole": "A m"}
    for key, unit in (("forces", MU0 * H0 * H0 * R), ("forces_stress", MU0 * H0 * H0 * R),
                      ("dipoles", H0 * R * R)):
        for reduced, si in zip(r[key], s[key]):
            for a, b in zip(reduced, si):
                assert abs(a * unit - b) <= 1e-9 * max(abs(v) for v in reduced) * unit, (key, a, b)


def check_summary(exe, case):
    p = run(exe, case, "--threads", "2")
    assert p.returncode == 0, f"exit {p.returncode}"
    assert "2 particles" in p.stdout and "GMRES" in p.stdout, p.stdout


def check_bad(exe, case, *args):
    p = run(exe, case, "--json", *args)
    assert p.returncode == 2, f"exit {p.returncode}, expected 2"
    assert p.stdout == "", f"stdout not empty: {p.stdout!r}"
    assert p.stderr.startswith("mrfluid: error: "), p.stderr


if __name__ == "__main__":
    mode, exe, case, *rest = sys.argv[1:]
    {"json": check_json, "summary": check_summary, "bad": check_bad}[mode](exe, case, *rest)
    print(f"{mode}: ok")
