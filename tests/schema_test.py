#!/usr/bin/env python3
"""Checks schema/scene.schema.json with a real JSON Schema validator (python3-jsonschema):
every scene in scenes/ validates; every broken scene marked "schema": true is rejected."""
import glob
import json
import os
import sys

import jsonschema

root = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
schema = json.load(open(os.path.join(root, "schema", "scene.schema.json")))
jsonschema.Draft202012Validator.check_schema(schema)
validator = jsonschema.Draft202012Validator(schema)


def reject_constant(name):
    raise ValueError(f"{name} is not JSON")


def load_strict(path):
    # Python's json accepts NaN and Infinity; JSON does not.
    with open(path, encoding="utf-8") as f:
        return json.loads(f.read(), parse_constant=reject_constant)


failures = 0
scenes = sorted(glob.glob(os.path.join(root, "scenes", "*.json")))
assert scenes, "no scenes found"
for path in scenes:
    errors = list(validator.iter_errors(load_strict(path)))
    for e in errors:
        print(f"FAIL {os.path.relpath(path, root)}: {'/'.join(map(str, e.absolute_path))}: {e.message}")
    failures += bool(errors)

cases = json.load(open(os.path.join(root, "tests", "broken", "cases.json")))["cases"]
for case in cases:
    path = os.path.join(root, "tests", "broken", case["file"])
    try:
        doc = load_strict(path)
        rejected = not validator.is_valid(doc)
    except ValueError:
        rejected = True  # not JSON at all
    if case["schema"] and not rejected:
        print(f"FAIL {case['file']}: the schema accepts a scene it should reject")
        failures += 1
    if not case["schema"] and rejected:
        print(f"FAIL {case['file']}: marked as beyond the schema, but the schema rejects it; mark it \"schema\": true")
        failures += 1

print(f"{len(scenes) + len(cases) - failures} passed, {failures} failed")
sys.exit(1 if failures else 0)
