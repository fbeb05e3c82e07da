#!/usr/bin/env python3
"""The house's measurements (issue 33): rooms, the largest files and functions, and the include
graph's arrows between rooms, with the ones that point up the floors named.

    python3 scripts/structure.py [--limit-file 500] [--limit-function 80] [--check]

A room is a folder of src/ (with its headers in include/pamctl/<room>/; the top-level headers and
sources are the room "base"), apps/pamctl is the room "apps". Functions come from Universal Ctags
(line and end fields). --check exits 1 when a file or function is over its limit and not listed
in EXCEPTIONS below with its reason, or when an include points up the floors.
"""
import argparse
import collections
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Bottom to top: a room may include its own floor and the floors below.
FLOORS = [
    ["base"],
    ["fuzzy", "reference", "model"],
    ["control"],
    ["fdi"],
    ["loop"],
    ["sim", "analysis", "hw", "live"],
    ["io"],
    ["report"],
    ["study", "identify", "tune", "rig"],
    ["apps"],
]
FLOOR = {room: i for i, rooms in enumerate(FLOORS) for room in rooms}

# Files or functions over the limits, and why (path or path:function).
EXCEPTIONS = {}


def room_of(path):
    """The room of a repository path (src/x/..., include/pamctl/x/..., apps/pamctl/...)."""
    parts = path.split("/")
    if parts[0] == "apps":
        return "apps"
    if parts[0] == "src":
        return parts[1] if len(parts) > 2 else "base"
    if parts[0] == "include" and parts[1] == "pamctl":
        return parts[2] if len(parts) > 3 else "base"
    return None


def code_files():
    out = subprocess.run(["git", "ls-files", "src", "include", "apps"], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout.split()
    return [f for f in out if f.endswith((".cpp", ".hpp")) and os.path.exists(os.path.join(ROOT, f))]


def line_count(path):
    with open(os.path.join(ROOT, path), encoding="utf-8", errors="replace") as f:
        return sum(1 for _ in f)


def functions(files):
    """(path, name, lines) of every function definition, from ctags."""
    out = subprocess.run(["ctags", "--fields=+ne", "--c++-kinds=f", "--extras=-F", "-o", "-"] + files, cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    result = []
    for row in out.splitlines():
        cols = row.split("\t")
        fields = dict(c.split(":", 1) for c in cols[3:] if ":" in c)
        if "line" in fields and "end" in fields:
            scope = fields.get("class", fields.get("namespace", ""))
            scope = re.sub(r"__anon[0-9a-f]+::?", "", scope).split("::")[-1]
            name = (scope + "::" if scope and scope != "pamctl" else "") + cols[0]
            result.append((cols[1], name, int(fields["end"]) - int(fields["line"]) + 1))
    return result


def includes(files):
    """(from room, to room, file, header) of every #include "pamctl/..." and local include."""
    edges = []
    pat = re.compile(r'^\s*#\s*include\s+"([^"]+)"')
    for f in files:
        src_room = room_of(f)
        with open(os.path.join(ROOT, f), encoding="utf-8", errors="replace") as fh:
            for line in fh:
                m = pat.match(line)
                if not m:
                    continue
                inc = m.group(1)
                if inc.startswith("pamctl/"):
                    target = room_of("include/" + inc)
                else:  # relative to src/ (private headers) or to the file's folder
                    cand = "src/" + inc
                    if os.path.exists(os.path.join(ROOT, cand)):
                        target = room_of(cand)
                    else:
                        target = src_room
                if target and target != src_room:
                    edges.append((src_room, target, f, inc))
    return edges


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit-file", type=int, default=500)
    ap.add_argument("--limit-function", type=int, default=80)
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    files = code_files()
    sizes = {f: line_count(f) for f in files}
    rooms = collections.defaultdict(list)
    for f in files:
        rooms[room_of(f)].append(f)
    code = sum(sizes.values())
    print(f"# pamctl's house: {len(rooms)} rooms, {len(files)} files, {code} lines (src, include, apps)\n")
    print("| room | floor | files | lines |\n|---|---|---|---|")
    for r in sorted(rooms, key=lambda r: (FLOOR.get(r, 99), r)):
        print(f"| {r} | {FLOOR.get(r, '?')} | {len(rooms[r])} | {sum(sizes[f] for f in rooms[r])} |")
    bad = []
    big = sorted(((n, f) for f, n in sizes.items() if f.startswith(("src/", "apps/"))), reverse=True)
    print(f"\n## Largest files (src/, apps/; limit {a.limit_file})\n")
    for n, f in big[:12]:
        flag = ""
        if n > a.limit_file:
            flag = " — exception: " + EXCEPTIONS[f] if f in EXCEPTIONS else " — OVER"
            if f not in EXCEPTIONS:
                bad.append(f)
        print(f"- {f}: {n}{flag}")
    fns = sorted(((n, f, name) for f, name, n in functions([f for f in files if f.endswith(".cpp") or
                                                           f.startswith("apps")])), reverse=True)
    print(f"\n## Longest functions (limit {a.limit_function})\n")
    over = [x for x in fns if x[0] > a.limit_function]
    for n, f, name in (over if len(over) > 12 else fns[:12]):
        key = f"{f}:{name}"
        flag = ""
        if n > a.limit_function:
            flag = " — exception: " + EXCEPTIONS[key] if key in EXCEPTIONS else " — OVER"
            if key not in EXCEPTIONS:
                bad.append(key)
        print(f"- {key}: {n}{flag}")
    print(f"\n{len(over)} functions over {a.limit_function} lines")
    edges = includes(files)
    pairs = collections.Counter((s, t) for s, t, _, _ in edges)
    up = [(s, t, f, h) for s, t, f, h in edges if FLOOR.get(t, 99) > FLOOR.get(s, 99)]
    print(f"\n## Include graph: {len(pairs)} room-to-room arrows, {len(up)} includes pointing up the floors\n")
    for s, t, f, h in up:
        print(f"- UP {s} (floor {FLOOR.get(s, '?')}) -> {t} (floor {FLOOR.get(t, '?')}): {f} includes {h}")
        bad.append(f"{f} -> {h}")
    unknown = sorted(r for r in rooms if r not in FLOOR)
    if unknown:
        print(f"\nrooms without a floor: {', '.join(unknown)}")
        bad.extend(unknown)
    if a.check and bad:
        print(f"\nstructure: {len(bad)} problems", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
