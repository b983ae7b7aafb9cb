#!/usr/bin/env python3
"""How long does a local Jacobian stay good? (perf/RESULTS.md, "What is left".)

  jacobian_compare.py NEW.bin OLD.bin [OLDER.bin ...]

The files are `jacobian_probe --dump`s of one run at several times. On NEW's stiff modes
(its projected, symmetrised Jacobian Z^T Jt Z, eigenvalues below -50/tau, Z the contacts'
null space) it compares each OLD Jacobian two ways: OLD's own Jt, and OLD's magnetic and
repulsive J with NEW's contact turning term (Jt - J of NEW), which a linearly implicit step
could recompute every step from its contacts (it is analytic). Prints the stiff block's
relative difference and the worst relative residual ||A_old v - lambda v|| / |lambda| over
NEW's ten stiffest modes. Needs numpy.
"""
import sys

import numpy as np


def load(path):
    with open(path, "rb") as f:
        n, r = (int(x) for x in np.frombuffer(f.read(16), dtype=np.int64))
        def matrix(cols):
            return np.frombuffer(f.read(8 * n * cols), dtype=np.float64).reshape((n, cols),
                                                                                 order="F")
        Jt, C, J = matrix(n), matrix(r), matrix(n)
    return Jt, C, J


def null_space(C):
    q, s, _ = np.linalg.svd(C, full_matrices=True)
    rank = int((s > 1e-10 * s[0]).sum()) if s.size else 0
    return q[:, rank:]


def sym(A):
    return 0.5 * (A + A.T)


def main():
    Jt1, C1, J1 = load(sys.argv[1])
    Z = null_space(C1)
    A1 = Z.T @ sym(Jt1) @ Z
    lam, V = np.linalg.eigh(A1)
    stiff = lam < -50
    P = V[:, stiff]
    print(f"{sys.argv[1]}: null space {Z.shape[1]}, {stiff.sum()} modes below -50/tau, "
          f"stiffest {lam[:4].round(1)}")
    for path in sys.argv[2:]:
        Jt0, _, J0 = load(path)
        for name, A in (("its own Jt", Jt0), ("its J with the new contacts' term", J0 + (Jt1 - J1))):
            A0 = Z.T @ sym(A) @ Z
            block = np.linalg.norm((A0 - A1) @ P) / np.linalg.norm(A1 @ P)
            worst = max(np.linalg.norm(A0 @ V[:, k] - lam[k] * V[:, k]) / abs(lam[k])
                        for k in range(min(10, len(lam))))
            print(f"  {path}, {name}: stiff block {block:.3f}, worst of the ten stiffest {worst:.3f}")


if __name__ == "__main__":
    main()
