#!/usr/bin/env python3
"""same-metrics.py LOCAL/results.json DISTRIBUTED/results.json: exits 1 unless the two sweeps have
the same variants (labels and overrides, in order) with bit-identical metrics, and the second was
collected from tasks (every variant names its node, calibration and normalised time). Prints every
difference. Used by scripts/test-slurm."""
import json
import sys

METRICS = ["rmse", "psnr_db", "relmse", "max_abs", "percent_above", "flip", "ssim"]

local, dist = (json.load(open(p)) for p in sys.argv[1:3])
problems = []
if [v["label"] for v in local["variants"]] != [v["label"] for v in dist["variants"]]:
    problems.append(f"variants differ: {[v['label'] for v in local['variants']]} against {[v['label'] for v in dist['variants']]}")
for a, b in zip(local["variants"], dist["variants"]):
    if a["overrides"] != b["overrides"]:
        problems.append(f"{a['label']}: overrides {a['overrides']} against {b['overrides']}")
    for m in METRICS:
        if a[m] != b[m]:  # exact: the same float EXRs measured by the same code
            problems.append(f"{a['label']}: {m} {a[m]!r} locally, {b[m]!r} collected")
    if not b.get("node") or not b.get("calibration_seconds") or not b.get("seconds_normalized"):
        problems.append(f"{b['label']}: no node, calibration or normalised time in the collected results")
if not dist.get("nodes"):
    problems.append("the collected results list no task nodes")
for p in problems:
    print("same-metrics:", p)
print(f"same-metrics: {len(local['variants'])} variants, {len(problems)} difference(s)")
sys.exit(1 if problems else 0)
