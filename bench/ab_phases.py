#!/usr/bin/python3
"""Whole `glint render` processes of two variants, interleaved round by round (these VMs drift by
20-40 % within minutes), and each --stats phase's median (min-max) per variant.

  bench/ab_phases.py ROUNDS SCENE 'LABEL:[/path/to/glint] [render args…]' …

A variant without a path runs build/src/glint. Example (docs/PERFORMANCE.md, "The write, again"):
  bench/ab_phases.py 10 s4k.json 'before:/tmp/old/build/src/glint' 'after:'
"""
import json, os, shlex, statistics, subprocess, sys, tempfile

def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    rounds, scene, variants = int(sys.argv[1]), sys.argv[2], sys.argv[3:]
    default = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'build', 'src', 'glint')
    phases = {v: {} for v in variants}
    with tempfile.TemporaryDirectory(prefix='glint-ab-') as out:  # made exclusively, removed after
        run(rounds, scene, variants, default, out, phases)
    for v in variants:
        cells = [f"{k} {statistics.median(x):.1f} ({min(x):.0f}-{max(x):.0f})" for k, x in phases[v].items()]
        print(v.split(':', 1)[0] + ': ' + '  '.join(cells) + ' ms')

def run(rounds, scene, variants, default, out, phases):
    for _ in range(rounds):
        for v in variants:
            args = shlex.split(v.split(':', 1)[1])
            exe = args.pop(0) if args and args[0].startswith('/') else default
            stats = os.path.join(out, 'stats.json')
            subprocess.run([exe, 'render', scene, '-q', '-o', os.path.join(out, 'out.exr'), '--stats', stats] + args, check=True)
            for p in json.load(open(stats))['phases']:
                phases[v].setdefault(p['name'], []).append(p['seconds'] * 1000)

main()
