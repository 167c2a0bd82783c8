#!/usr/bin/env python3
"""docs/FORMAT.md lists every key of every object in the scene schema: walks the schema from its
root (independently of scripts/gen_format_doc.py) and checks that each object's keys all appear
in one table of FORMAT.md. Fails naming the object and the keys that are missing."""
import json
import os
import re
import sys

root = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
schema = json.load(open(os.path.join(root, "schema", "scene.schema.json"), encoding="utf-8"))
doc = open(os.path.join(root, "docs", "FORMAT.md"), encoding="utf-8").read()


def resolve(node):
    while isinstance(node, dict) and "$ref" in node:
        target = schema
        for part in node["$ref"].split("/")[1:]:
            target = target[part]
        node = {**target, **{k: v for k, v in node.items() if k != "$ref"}}
    return node


objects = []  # (where, set of keys)
seen = set()


def walk(node, where):
    node = resolve(node)
    if not isinstance(node, dict) or id(node) in seen and False:
        return
    key = json.dumps(node, sort_keys=True)
    if key in seen:
        return
    seen.add(key)
    props = node.get("properties")
    if isinstance(props, dict):
        keys = {k for k, v in props.items() if isinstance(v, dict)}
        if keys:
            objects.append((where, keys))
        for k, v in props.items():
            if isinstance(v, dict):
                walk(v, f"{where}.{k}")
    for i, branch in enumerate(node.get("oneOf", [])):
        b = resolve(branch)
        if isinstance(b, dict) and isinstance(b.get("properties"), dict) and "const" in b["properties"].get("type", {}):
            own = {k for k, v in b["properties"].items() if k != "type" and isinstance(v, dict)}
            if own:
                objects.append((f"{where} (type {b['properties']['type']['const']})", own))
            for k, v in b["properties"].items():
                if k != "type" and isinstance(v, dict):
                    walk(v, f"{where}.{k}")
        else:
            walk(branch, f"{where} (form {i})")
    if isinstance(node.get("items"), dict):
        walk(node["items"], where + "[]")
    if isinstance(node.get("additionalProperties"), dict):
        walk(node["additionalProperties"], where + ".<name>")


walk(schema, "<root>")
tables = []
for block in re.split(r"\n\s*\n", doc):
    rows = re.findall(r"^\| `([^`]+)`", block, re.M)
    if rows:
        tables.append(set(rows))
passed = failed = 0
for where, keys in objects:
    if any(keys <= t for t in tables):
        passed += 1
    else:
        best = max(tables, key=lambda t: len(keys & t))
        print(f"FORMAT.md has no table with every key of {where}: missing {sorted(keys - best)}")
        failed += 1
print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
