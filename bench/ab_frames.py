#!/usr/bin/python3
"""raster_vs_llvmpipe builds side by side: each round runs every binary once, in an order shuffled
per round (seeded by the round, so reruns repeat it), and reports per binary and mesh size the
median (min-max) of Glint's 2-thread frame, llvmpipe's where it ran, and their ratio's median.

  bench/ab_frames.py ROUNDS NAME=PATH [NAME=PATH …] -- RASTER_VS_LLVMPIPE_ARGS…

Give one binary twice under names of different lengths to see the noise: the environment's size
moves where the stack falls, which moved a frame by 4 % before the lane arrays were aligned
(docs/PERFORMANCE.md, stop 41). Example:
  bench/ab_frames.py 10 base=/tmp/a/raster_vs_llvmpipe new=build-bench/bench/raster_vs_llvmpipe \\
      -- --textured --depth-only 0 --sizes 40000,1000000 --repeats 5
"""
import collections
import random
import statistics
import subprocess
import sys


def main():
    if '--' not in sys.argv or len(sys.argv) < 4:
        sys.exit(__doc__)
    split = sys.argv.index('--')
    rounds = int(sys.argv[1])
    binaries = [a.split('=', 1) for a in sys.argv[2:split]]
    args = sys.argv[split + 1:]
    glint, llvmpipe = collections.defaultdict(list), collections.defaultdict(list)
    for r in range(rounds):
        order = list(binaries)
        random.Random(r).shuffle(order)
        for name, path in order:
            out = subprocess.run([path] + args, capture_output=True, text=True, check=True).stdout
            for line in out.splitlines():
                f = line.split()
                # "triangles  WxH  glint2 ms  glint1 ms  llvmpipe ms …" rows of the frame table
                if len(f) > 4 and f[0].isdigit() and 'x' in f[1] and f[1][0].isdigit():
                    glint[(name, int(f[0]))].append(float(f[2]))
                    try:
                        llvmpipe[(name, int(f[0]))].append(float(f[4]))
                    except ValueError:  # --glint-only
                        pass
    spread = lambda v: f"{statistics.median(v):.2f} ({min(v):.2f}-{max(v):.2f})"
    for key in sorted(glint):
        row = f"{key[0]:10s} {key[1]:>9d}  glint {spread(glint[key])} ms"
        if llvmpipe[key]:
            ratio = statistics.median(g / l for g, l in zip(glint[key], llvmpipe[key]))
            row += f"  llvmpipe {spread(llvmpipe[key])} ms  ratio {ratio:.3f}"
        print(row)


main()
