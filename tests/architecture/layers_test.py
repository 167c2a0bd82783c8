#!/usr/bin/env python3
"""The stages of src/ depend on each other one way (docs/ARCHITECTURE.md): a file may include
headers of its own folder and of folders earlier in LAYERS, never of a later one. Also checks
that no function body in src/ is longer than 100 lines (a brace-matching scan of definitions
at namespace level). Fails listing every offending include or function."""
import pathlib
import re
import sys

LAYERS = ["core", "colorio", "texture", "scene", "film", "raster", "plan", "trace", "shading", "technique", "render", "compare", "imageio", "cluster", "app"]
MAX_FUNCTION_LINES = 100

src = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[2] / "src")
rank = {d: i for i, d in enumerate(LAYERS)}
problems = []
for f in sorted(src.glob("*/*")):
    if f.suffix not in (".h", ".cpp", ".def"):
        continue
    folder = f.parent.name
    if folder not in rank:
        problems.append(f"{f}: folder {folder} is not in the layer list")
        continue
    for n, line in enumerate(f.read_text().splitlines(), 1):
        m = re.match(r'\s*#include "([a-z_]+)/', line)
        if m and m.group(1) in rank and rank[m.group(1)] > rank[folder]:
            problems.append(f"{f}:{n}: {folder}/ includes {m.group(1)}/, a later stage")

# Function length: a "{" that ends a signature line outside any other body (namespace level, or a
# class body's member definitions) starts a function; its length runs to the matching "}".
for f in sorted(src.glob("*/*.cpp")) + sorted(src.glob("*/*.h")):
    stack = []  # kinds of the open braces: "ns", "type", "fn", "other"
    start, name = None, ""
    for n, line in enumerate(f.read_text().splitlines(), 1):
        code = re.sub(r'"(\\.|[^"\\])*"|//.*', "", line)
        for i, ch in enumerate(code):
            if ch == "{":
                head = code[:i]
                if re.search(r"\bnamespace\b", head) or re.match(r'\s*extern "C"', line):
                    kind = "ns"
                elif re.search(r"\b(struct|class|enum|union)\b", head) and "(" not in head:
                    kind = "type"
                elif all(k in ("ns", "type") for k in stack) and i == len(code.rstrip()) - 1 and ("(" in code or ")" in code or start is None and re.search(r"\)\s*(const|override|noexcept|->.*)?\s*{$", code.strip())):
                    kind = "fn"
                    start, name = n, code.strip()[:80]
                else:
                    kind = "other"
                stack.append(kind)
            elif ch == "}" and stack:
                kind = stack.pop()
                if kind == "fn" and start is not None:
                    if n - start + 1 > MAX_FUNCTION_LINES:
                        problems.append(f"{f}:{start}: a function of {n - start + 1} lines: {name}")
                    start = None

for p in problems:
    print(p)
print(f"{len(problems)} problem(s)")
sys.exit(1 if problems else 0)
