#!/usr/bin/python3
"""Whole processes of several glint binaries, start to exit as a user runs them, interleaved in a
shuffled order round by round (these VMs drift by 20-40 % within minutes): each one's median
(min-max) wall time.

  bench/ab_process.py ROUNDS 'ARGS' /path/to/glint …

Example (docs/PERFORMANCE.md, stop 44):
  bench/ab_process.py 30 'render scenes/showcase.json -q -o /tmp/o.exr' /tmp/base/glint build/src/glint
"""
import random, shlex, statistics, subprocess, sys, time

def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    rounds, args, binaries = int(sys.argv[1]), shlex.split(sys.argv[2]), sys.argv[3:]
    wall = {b: [] for b in binaries}
    for _ in range(rounds):
        order = binaries[:]
        random.shuffle(order)
        for b in order:
            start = time.perf_counter()
            subprocess.run([b] + args, check=True, stdout=subprocess.DEVNULL)
            wall[b].append((time.perf_counter() - start) * 1000)
    for b in binaries:
        print(f"{b}: {statistics.median(wall[b]):.1f} ms ({min(wall[b]):.1f}-{max(wall[b]):.1f})")

main()
