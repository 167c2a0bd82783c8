#!/usr/bin/env python3
"""Loads a `glint compare` report.html in real headless Chromium (Debian's chromium) and checks
that it works: no console errors; the plot drawn; every embedded image (RGBE payloads and heatmap
PNGs) decoded; and that zooming (a wheel event on the viewer), A/B flipping (the space key) and
the exposure slider each change the viewer's pixels, both by the page's own checksum of its
canvases and by the difference of screenshots taken before and after.

The interactions are DOM events the page dispatches to its own handlers when loaded with
#test=zoom|flip|exposure (Chromium's command line cannot send input). Usage:
report_browser_test.py GLINT_EXE SOURCE_DIR WORK_DIR"""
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
         "--disable-component-update", "--disable-sync", "--hide-scrollbars", "--window-size=1300,1700",
         "--virtual-time-budget=8000", "--enable-logging=stderr", "--v=0"]
failures, checks = 0, 0


def check(ok, message):
    global failures, checks
    checks += 1
    if not ok:
        print("FAIL " + message)
        failures += 1


def load(hook):
    """The page's body attributes, console lines and a screenshot, with #test=hook ("" for none)."""
    url = page + (f"#test={hook}" if hook else "")
    with tempfile.TemporaryDirectory() as profile:
        dom = subprocess.run([chromium, *flags, f"--user-data-dir={profile}", "--dump-dom", url], capture_output=True, text=True, timeout=120)
    shot = os.path.join(out, f"screenshot-{hook or 'plain'}.png")
    with tempfile.TemporaryDirectory() as profile:
        run = subprocess.run([chromium, *flags, f"--user-data-dir={profile}", f"--screenshot={shot}", url], capture_output=True, text=True, timeout=120)
    body = re.search(r"<body([^>]*)>", dom.stdout)
    attrs = dict(re.findall(r'data-([a-z-]+)="([^"]*)"', body.group(1))) if body else {}
    errors = re.search(r'<p id="errors">([^<]*)</p>', dom.stdout)
    console = [l for l in (dom.stderr + run.stderr).splitlines() if "CONSOLE" in l]
    return attrs, (errors.group(1).strip() if errors else "no #errors element"), console, shot


def viewer_crop(shot, box):
    """The viewer's panes cut out of a screenshot (box: "x,y,w,h" from the page)."""
    x, y, w, h = (int(v) for v in box.split(","))
    cropped = shot[:-4] + "-viewer.png"
    subprocess.run(["oiiotool", shot, "--cut", f"{w}x{h}+{x}+{y}", "-o", cropped], check=True)
    return cropped


def screenshots_differ(a, b, box):
    """idiff exits 2 (FAILURE) when over 1 % of the viewer's pixels differ by more than 0.02."""
    r = subprocess.run(["idiff", "-fail", "0.02", "-failpercent", "1", viewer_crop(a, box), viewer_crop(b, box)], capture_output=True, text=True)
    return r.returncode >= 2, (r.stdout or r.stderr).strip().splitlines()[-2:]


plain, plain_errors, plain_console, plain_shot = load("")
total, ok = int(plain.get("images-total", "-1")), int(plain.get("images-ok", "-2"))
check(total > 0 and ok == total, f"images: {ok} of {total} decoded (body attributes {plain})")
check(plain.get("plot-ok") == "1", f"the SVG plot did not render (plot-ok={plain.get('plot-ok')})")
check(re.fullmatch(r"\d+,\d+,\d+,\d+", plain.get("viewer-box", "")), f"no viewer box ({plain})")
check(plain.get("ready") == "1" and not plain_errors, f"the page did not finish: {plain_errors!r}")
check(os.path.exists(plain_shot), "no screenshot written")
if os.path.exists(plain_shot):
    stats = subprocess.run(["oiiotool", "--stats", plain_shot], capture_output=True, text=True).stdout
    m = re.search(r"Stats StdDev:\s*([\d.eE+-]+)\s+([\d.eE+-]+)\s+([\d.eE+-]+)", stats)
    check(m and max(float(v) for v in m.groups()) >= 0.02, f"the screenshot looks blank: {stats.strip()[:300]}")
console = list(plain_console)
for hook in ["zoom", "flip", "exposure"]:
    attrs, errors, lines, shot = load(hook)
    console += lines
    check(attrs.get("test-hook") == hook and not errors, f"#{hook}: the hook did not run ({attrs}, {errors!r})")
    check(attrs.get("panes-changed") == "1", f"#{hook}: the viewer's canvases did not change ({attrs})")
    if hook == "flip":
        check(attrs.get("flip-changed") == "1", f"#flip: the space key did not change the variant pane ({attrs})")
    if os.path.exists(plain_shot) and os.path.exists(shot):
        differ, summary = screenshots_differ(plain_shot, shot, plain.get("viewer-box", "0,0,1300,1700"))
        check(differ, f"#{hook}: the screenshot is the same as without it ({summary})")
# A distributed sweep's report (glint compare --slurm, its tasks run here by hand, then --collect):
# the same page, its times normalised by each task's calibration, which the summary says.
dist = os.path.join(work, "browser-report-distributed")
shutil.rmtree(dist, ignore_errors=True)
sweep = [os.path.join(root, "scenes", "shadows-stencil.json"), "--vary", "lights.bulb.shadow.mode=zpass,zfail", "--repeat", "1"]
subprocess.run([glint, "compare", *sweep, "--slurm", "--dry-run", "-o", dist], check=True, stdout=subprocess.DEVNULL)
for task in range(3):
    subprocess.run([glint, "compare", "--task", str(task), "-o", dist, "-q"], check=True)
subprocess.run([glint, "compare", "--collect", dist, "-q"], check=True, stdout=subprocess.DEVNULL)
page = "file://" + os.path.abspath(os.path.join(dist, "report.html"))
with tempfile.TemporaryDirectory() as profile:
    dom = subprocess.run([chromium, *flags, f"--user-data-dir={profile}", "--dump-dom", page], capture_output=True, text=True, timeout=120)
check('data-ready="1"' in dom.stdout and 'data-plot-ok="1"' in dom.stdout, "the distributed sweep's report did not finish or plot")
check("Distributed over 3 Slurm tasks" in dom.stdout and "normalised to the reference task" in dom.stdout,
      "the distributed report's summary does not say its times are normalised")
console += [l for l in dom.stderr.splitlines() if "CONSOLE" in l]
bad = [l for l in console if re.search(r"Uncaught|Error|error|failed|warn", l)]
check(not bad, "console errors or warnings:\n  " + "\n  ".join(bad))
print(f"{checks - failures} passed, {failures} failed")
sys.exit(1 if failures else 0)
