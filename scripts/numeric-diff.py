#!/usr/bin/env python3
"""How far two output trees differ numerically (for a change that is not byte-identical).

    python3 scripts/numeric-diff.py OLD_DIR NEW_DIR

OLD_DIR and NEW_DIR hold the same cases (e.g. the trees `scripts/compare-outputs.sh --keep DIR`
leaves in DIR/old and DIR/new). For every log.csv / log.aborted.csv: rows, the largest absolute
difference over all columns and the column where it occurs (and its relative size against that
column's largest magnitude). For every metrics.json / aborted.json: the largest absolute and
relative difference of any number (timing keys left out) and its key. Files that are
byte-identical are reported as such. Standard library only. Exit 0.
"""

import csv
import json
import math
import os
import sys

TIMING = {"wall_time_s", "controller_median_ns"}


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def num(x):
    try:
        return float(x)
    except ValueError:
        return None


def diff_csv(a, b):
    ha, ra = read_csv(a)
    hb, rb = read_csv(b)
    if ha != hb:
        return "header differs: only old %s, only new %s" % (
            sorted(set(ha) - set(hb)),
            sorted(set(hb) - set(ha)),
        )
    if len(ra) != len(rb):
        return "rows differ: %d old, %d new" % (len(ra), len(rb))
    worst, col, scale = 0.0, None, {}
    ncols = 0
    for x, y in zip(ra, rb):
        for i, (u, v) in enumerate(zip(x, y)):
            fu, fv = num(u), num(v)
            if fu is None or fv is None:
                if u != v:
                    return "non-numeric cell differs in column %s: %r vs %r" % (ha[i], u, v)
                continue
            if math.isnan(fu) and math.isnan(fv):
                continue
            scale[i] = max(scale.get(i, 0.0), abs(fu))
            d = abs(fu - fv)
            if d > worst:
                worst, col = d, i
    differing = set()
    for x, y in zip(ra, rb):
        for i, (u, v) in enumerate(zip(x, y)):
            if u != v:
                differing.add(ha[i])
    ncols = len(differing)
    if col is None:
        return "numerically identical (%d rows)" % len(ra)
    rel = worst / scale[col] if scale.get(col) else float("inf")
    return "%d rows, %d of %d columns differ; max |diff| %.3g in %s (%.2g of max |%s|)" % (
        len(ra),
        ncols,
        len(ha),
        worst,
        ha[col],
        rel,
        ha[col],
    )


def flatten(d, prefix=""):
    if isinstance(d, dict):
        for k, v in d.items():
            if k in TIMING:
                continue
            yield from flatten(v, prefix + "." + k if prefix else k)
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from flatten(v, "%s[%d]" % (prefix, i))
    elif isinstance(d, (int, float)) and not isinstance(d, bool):
        yield prefix, float(d)
    else:
        yield prefix, d


def diff_json(a, b):
    fa = dict(flatten(json.load(open(a))))
    fb = dict(flatten(json.load(open(b))))
    if fa.keys() != fb.keys():
        return "keys differ: only old %s, only new %s" % (sorted(fa.keys() - fb.keys()), sorted(fb.keys() - fa.keys()))
    worst_abs, worst_rel, kabs, krel = 0.0, 0.0, None, None
    for k, u in fa.items():
        v = fb[k]
        if isinstance(u, float) and isinstance(v, float):
            d = abs(u - v)
            if d > worst_abs:
                worst_abs, kabs = d, k
            r = d / max(abs(u), abs(v)) if d > 0 else 0.0
            if r > worst_rel:
                worst_rel, krel = r, k
        elif u != v:
            return "value differs at %s: %r vs %r" % (k, u, v)
    if kabs is None:
        return "identical without timing keys"
    return "max |diff| %.3g at %s; max relative %.2g at %s" % (worst_abs, kabs, worst_rel, krel)


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    old, new = sys.argv[1], sys.argv[2]
    for root, _, files in sorted(os.walk(old)):
        for name in sorted(files):
            a = os.path.join(root, name)
            rel = os.path.relpath(a, old)
            b = os.path.join(new, rel)
            if not (name.endswith(".csv") or name.endswith(".json")) or name == ".pamctl-result.json":
                continue
            if not os.path.exists(b):
                print("MISSING  %s" % rel)
                continue
            if open(a, "rb").read() == open(b, "rb").read():
                print("same     %s" % rel)
                continue
            what = diff_csv(a, b) if name.endswith(".csv") else diff_json(a, b)
            print("DIFFERS  %s: %s" % (rel, what))
    return 0


if __name__ == "__main__":
    sys.exit(main())
