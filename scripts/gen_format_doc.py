#!/usr/bin/env python3
"""Generates docs/FORMAT.md from schema/scene.schema.json (never edit FORMAT.md by hand).
  gen_format_doc.py          write docs/FORMAT.md
  gen_format_doc.py --check  exit 1 if docs/FORMAT.md is not what the schema generates

Every object reachable from the root gets a section with a table of all its keys: a $defs entry
once (its section is linked wherever it is used), an inline object under the path that reaches it
("lights[].attenuation", "materials.<name>.diffuse (textured)"), each branch of a oneOf that is
an object (a shape's or a light's "type", a technique's object form) as a subsection.
tests/format_doc_test.py checks, independently, that every key of every object is in a table."""
import json
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCHEMA = os.path.join(ROOT, "schema", "scene.schema.json")
OUT = os.path.join(ROOT, "docs", "FORMAT.md")

# Section titles for $defs entries (the others are titled by their name).
DEF_TITLES = {"lookAt": "look_at", "transformStep": "transform (one step)", "shadowTechnique": "shadow",
              "textureRgb": "textured colour term", "sampler": "texture binding (sampler)"}
# Plain values: described once under "Values", never given a section.
VALUE_DEFS = {"number", "vec3", "rgb", "transform"}


def anchor(title):
    a = re.sub(r"[^a-z0-9 _-]", "", title.lower()).strip().replace(" ", "-")
    return a


class Doc:
    def __init__(self, schema):
        self.schema = schema
        self.defs = schema["$defs"]
        self.sections = []   # (title, node, path)
        self.def_section = {}  # def name → title
        self.queued = set()

    def def_of(self, node):
        """The $defs entry a node refers to as a whole ("#/$defs/NAME"), else None."""
        if "$ref" not in node:
            return None
        parts = node["$ref"].split("/")
        return parts[2] if len(parts) == 3 else None

    def resolve(self, node):
        seen = 0
        while "$ref" in node and seen < 10:
            ref = node["$ref"].split("/")[1:]
            target = self.schema
            for part in ref:
                target = target[part]
            node = {**target, **{k: v for k, v in node.items() if k != "$ref"}}
            seen += 1
        return node

    def title_for_def(self, name):
        return DEF_TITLES.get(name, name)

    def link(self, title, text=None):
        return f"[{text or title}](#{anchor(title)})"

    # The type column; queues sections for the objects it names.
    def type_of(self, node, path):
        if "$ref" in node and not self.def_of(node):  # a part of a definition (#/$defs/sampler/properties/filter)
            parts = node["$ref"].split("/")
            node = self.resolve(node)
            if "properties" in node:  # an object: one section however many places use it
                title = f"{self.title_for_def(parts[2])}.{parts[-1]}"
                self.queue(title, node, title)
                return self.link(title, "object")
        d = self.def_of(node)
        if d == "transform":
            self.queue_def("transformStep")
        if d in VALUE_DEFS:
            return {"vec3": "[x, y, z]", "rgb": "colour", "number": "number", "transform": "transform"}[d] + \
                   (" (" + self.link(self.title_for_def("transformStep"), "steps") + ")" if d == "transform" else "")
        if d:
            self.queue_def(d)
            return self.link(self.title_for_def(d))
        if "const" in node:
            return json.dumps(node["const"])
        if "enum" in node:
            return " \\| ".join(json.dumps(v, ensure_ascii=False) for v in node["enum"])
        if "oneOf" in node:
            parts = []
            for i, branch in enumerate(node["oneOf"]):
                if "properties" in self.resolve(branch) and not self.def_of(branch):
                    title = f"{path} (object form)"
                    self.queue(title, branch, path)
                    parts.append(self.link(title, "an object"))
                else:
                    parts.append(self.type_of(branch, path))
            return " or ".join(parts)
        t = node.get("type", "any")
        if t == "array" and "items" in node:
            return f"array of {self.type_of(node['items'], path + '[]')}"
        if t == "object" and isinstance(node.get("additionalProperties"), dict):
            return f"object: name → {self.type_of(node['additionalProperties'], path + '.<name>')}"
        if t == "object" and "properties" in node:
            self.queue(path, node, path)
            return self.link(path, "object")
        rng = [f"{sym} {node[k]}" for k, sym in (("minimum", "≥"), ("exclusiveMinimum", ">"), ("maximum", "≤"), ("exclusiveMaximum", "<")) if k in node]
        return t + (f" ({', '.join(rng)})" if rng else "")

    def default_of(self, node):
        if "$ref" in node and not self.def_of(node):
            node = self.resolve(node)
        if "default" in node:
            return "`" + json.dumps(node["default"], ensure_ascii=False) + "`"
        d = self.def_of(node)
        if d and "default" in self.defs.get(d, {}):
            return "`" + json.dumps(self.defs[d]["default"], ensure_ascii=False) + "`"
        return "—"

    def description_of(self, node):
        if "$ref" in node and not self.def_of(node):
            node = self.resolve(node)
        if "description" in node:
            return node["description"]
        d = self.def_of(node)
        return self.defs.get(d, {}).get("description", "") if d else ""

    def queue_def(self, name):
        title = self.title_for_def(name)
        if name not in self.def_section:
            self.def_section[name] = title
            self.queue(title, self.defs[name], title)

    def queue(self, title, node, path):
        if title in self.queued:
            return
        self.queued.add(title)
        self.sections.append((title, node, path))

    def table(self, props, required, path):
        lines = ["| key | type | default | meaning |", "|---|---|---|---|"]
        for key, node in props.items():
            if node is True or node is False:
                continue
            req = " (required)" if key in required else ""
            child = f"{path}.{key}" if path else key
            lines.append(f"| `{key}`{req} | {self.type_of(node, child)} | {self.default_of(node)} | {self.description_of(node)} |")
        return "\n".join(lines)

    def section(self, title, node, path, level="##"):
        node = self.resolve(node)
        out = [f"{level} {title}", ""]
        if node.get("description"):
            out += [node["description"], ""]
        props = node.get("properties", {})
        shown = {k: v for k, v in props.items() if isinstance(v, dict)}
        if shown:
            out += [self.table(shown, node.get("required", []), path), ""]
        for branch in node.get("oneOf", []):
            b = self.resolve(branch)
            if "properties" not in b:
                continue
            kind = b["properties"].get("type", {}).get("const")
            if kind is None:  # the object form of a value that may also be a constant or a name
                if not self.def_of(branch):
                    out += ["Written as an object:", "", self.table(b["properties"], b.get("required", []), path), ""]
                continue
            own = {k: v for k, v in b["properties"].items() if k != "type" and isinstance(v, dict)}
            out += [f"### `\"type\": \"{kind}\"`", ""]
            if b.get("description"):
                out += [b["description"], ""]
            out += [self.table(own, b.get("required", []), f"{path}") if own else "No further keys.", ""]
        return out

    def generate(self):
        s = self.schema
        out = ["<!-- Generated by scripts/gen_format_doc.py from schema/scene.schema.json. Do not edit by hand. -->",
               "", f"# {s['title']}", "", s["description"], "",
               "The schema file is the specification; this page is generated from it, and lists every key of every object",
               "in it (tests/format_doc_test.py checks that). Add `\"$schema\": \"../schema/scene.schema.json\"` (a path",
               "relative to your scene) for editor completion; `glint scene-from` writes it.", "",
               "## Top level", "", self.table(s["properties"], s.get("required", []), ""), ""]
        i = 0
        while i < len(self.sections):  # sections queue further sections as their tables are made
            title, node, path = self.sections[i]
            out += self.section(title, node, path)
            i += 1
        out += ["## Values", "", "- **colour**: " + self.defs["rgb"]["description"], "- **transform**: " + self.defs["transform"]["description"],
                "- Unknown keys are errors (with a \"did you mean\" suggestion); so are keys that do not apply to the chosen `type`.",
                "- Command-line overrides `-D key.path=value` set any value before validation: `-D camera.fov=30`, "
                "`-D lights.key.intensity=[1,0.9,0.8]` (array elements by index or by `name`).", ""]
        return "\n".join(out)


text = Doc(json.load(open(SCHEMA, encoding="utf-8"))).generate()
if "--check" in sys.argv:
    current = open(OUT, encoding="utf-8").read() if os.path.exists(OUT) else ""
    if current != text:
        print("docs/FORMAT.md is stale: run scripts/gen_format_doc.py and commit the result")
        print("0 passed, 1 failed")
        sys.exit(1)
    print("1 passed, 0 failed")
else:
    open(OUT, "w", encoding="utf-8").write(text)
    print(f"wrote {os.path.relpath(OUT, ROOT)}")
