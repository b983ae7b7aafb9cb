#!/usr/bin/env python3
"""Centres of straight chains along the field at a given gap, for bem_bench --positions.

Two rows of 17 chains of 10 particles (every third chain slanted by 0.3 R a particle),
plus one free particle: 341 particles, the seed's 10 % case, in its 158 x 66.7 R box.
Adjacent particles in a chain are `gap` R apart (surface to surface, R = 1).

    python3 perf/chains.py 0.01 > chains.txt
    build/bin/bem_bench --count 341 --positions chains.txt --accuracy 1e-3 --reference
"""
import sys

gap = float(sys.argv[1]) if len(sys.argv) > 1 else 0.04
for row in range(2):
    for i in range(17):
        for j in range(10):
            slant = 0.3 * j if i % 3 == 0 else 0.0
            # The slant moves the centre sideways by 0.3 R a step, so the step along the
            # field shrinks to keep the surfaces `gap` apart.
            step = ((2 + gap) ** 2 - (0.3 if i % 3 == 0 else 0.0) ** 2) ** 0.5
            print(f"{5 + 9 * i + slant},{5 + 30 * row + 1 + j * step}")
print("150,60")
