#!/usr/bin/env python3
"""Runs one bench once on tiny inputs and checks what it writes; never a timing.

    run_bench.py --bench BINARY --name NAME --scratch DIR --source ROOT -- ARG ...

1. BINARY --help exits 0 and prints the options on stdout;
2. BINARY ARG ... --json DIR/NAME.json exits 0 ("{scratch}" in an ARG stands for DIR);
3. scripts/bench-report --check accepts the document, and its bench is NAME;
4. scripts/bench-report renders it: the section of NAME carries the command and every
   table's title, and every other stage has its section.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys

HEADINGS = {"scenes": "Scenes", "proxy": "Proxy", "heights": "Heights", "planner": "Planner",
            "render": "Render", "mvs": "MVS", "evaluate": "Evaluate", "flight": "Flight"}


def fail(msg):
    sys.stderr.write("FAIL: %s\n" % msg)
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench", required=True)
    ap.add_argument("--name", required=True)
    ap.add_argument("--scratch", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("args", nargs="*")
    a = ap.parse_args()
    shutil.rmtree(a.scratch, ignore_errors=True)
    os.makedirs(a.scratch)
    report = [sys.executable, os.path.join(a.source, "scripts", "bench-report")]

    h = subprocess.run([a.bench, "--help"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       text=True)
    if h.returncode != 0 or "--json" not in h.stdout:
        fail("%s --help: exit %d, stdout without --json:\n%s%s" % (a.bench, h.returncode, h.stdout,
                                                                   h.stderr))

    json_path = os.path.join(a.scratch, a.name + ".json")
    cmd = [a.bench] + [x.replace("{scratch}", a.scratch) for x in a.args] + ["--json", json_path]
    print("running:", " ".join(cmd), flush=True)
    r = subprocess.run(cmd, cwd=a.source)
    if r.returncode != 0:
        fail("%s exited %d" % (" ".join(cmd), r.returncode))
    if subprocess.run(report + ["--check", json_path]).returncode != 0:
        fail("bench-report --check rejects %s" % json_path)
    with open(json_path, encoding="utf-8") as f:
        doc = json.load(f)
    if doc["bench"] != a.name:
        fail('%s: bench "%s", expected "%s"' % (json_path, doc["bench"], a.name))
    if not doc["tables"] or not any(t["rows"] for t in doc["tables"]):
        fail("%s: no table with a row" % json_path)

    md_path = os.path.join(a.scratch, "benchmarks.md")
    if subprocess.run(report + ["--dir", a.scratch, "--out", md_path]).returncode != 0:
        fail("bench-report could not render %s" % a.scratch)
    with open(md_path, encoding="utf-8") as f:
        text = f.read()
    sections = {}
    current = None
    for line in text.splitlines():
        if line.startswith("## "):
            current = line[3:].strip()
            sections[current] = []
        elif current:
            sections[current].append(line)
    for heading in HEADINGS.values():
        if heading not in sections:
            fail("%s: no section '## %s'" % (md_path, heading))
    body = "\n".join(sections[HEADINGS[a.name]])
    if doc["command"] not in body:
        fail("%s: section %s lacks the command %s" % (md_path, HEADINGS[a.name], doc["command"]))
    for t in doc["tables"]:
        if "### " + t["title"] not in body:
            fail("%s: section %s lacks the table '%s'" % (md_path, HEADINGS[a.name], t["title"]))
    rows = sum(len(t["rows"]) for t in doc["tables"])
    print("ok: %d tables, %d rows" % (len(doc["tables"]), rows))


if __name__ == "__main__":
    main()
