#!/usr/bin/env python3
"""Loads a `glint compare` report.html in real headless Chromium (Debian's chromium) and checks
that it rendered: no console errors, the SVG plot and every image present and decoded, and a
screenshot that is not blank. Usage: report_browser_test.py GLINT_EXE SOURCE_DIR WORK_DIR"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

glint, root, work = sys.argv[1], sys.argv[2], sys.argv[3]
chromium = shutil.which("chromium")
if not chromium:
    print("chromium is not installed (apt-get install chromium): cannot run the browser test")
    print("0 passed, 1 failed")
    sys.exit(1)

out = os.path.join(work, "browser-report")
subprocess.run([glint, "compare", os.path.join(root, "scenes", "compare-shadows.json"), "-o", out, "--repeat", "1", "-q"],
               check=True, stdout=subprocess.DEVNULL)
page = "file://" + os.path.abspath(os.path.join(out, "report.html"))
flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--hide-scrollbars", "--window-size=1200,1600",
         "--virtual-time-budget=5000", "--enable-logging=stderr", "--v=0"]
failures = 0
with tempfile.TemporaryDirectory() as profile:
    dom = subprocess.run([chromium, *flags, f"--user-data-dir={profile}", "--dump-dom", page], capture_output=True, text=True, timeout=120)
with tempfile.TemporaryDirectory() as profile:
    shot = os.path.join(out, "screenshot.png")
    shotrun = subprocess.run([chromium, *flags, f"--user-data-dir={profile}", f"--screenshot={shot}", page],
                             capture_output=True, text=True, timeout=120)

body = re.search(r"<body([^>]*)>", dom.stdout)
attrs = dict(re.findall(r'data-([a-z-]+)="([^"]*)"', body.group(1))) if body else {}
total, ok = int(attrs.get("images-total", "-1")), int(attrs.get("images-ok", "-2"))
if total <= 0 or ok != total:
    print(f"FAIL images: {ok} of {total} decoded (body attributes {attrs})")
    failures += 1
if attrs.get("plot-ok") != "1":
    print(f"FAIL the SVG plot did not render (plot-ok={attrs.get('plot-ok')})")
    failures += 1
console_errors = [l for l in (dom.stderr + shotrun.stderr).splitlines() if "CONSOLE" in l and ("Uncaught" in l or "Error" in l)]
if console_errors:
    print("FAIL console errors:\n  " + "\n  ".join(console_errors))
    failures += 1
# Not blank: the screenshot's pixel values vary (oiiotool from openimageio-tools).
if not os.path.exists(shot):
    print("FAIL no screenshot written")
    failures += 1
else:
    stats = subprocess.run(["oiiotool", "--stats", shot], capture_output=True, text=True).stdout
    m = re.search(r"Stats StdDev:\s*([\d.eE+-]+)\s+([\d.eE+-]+)\s+([\d.eE+-]+)", stats)
    if not m or max(float(v) for v in m.groups()) < 0.02:
        print(f"FAIL the screenshot looks blank: {stats.strip()[:300]}")
        failures += 1
print(f"{4 - failures} passed, {failures} failed")
sys.exit(1 if failures else 0)
