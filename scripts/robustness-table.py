#!/usr/bin/env python3
"""RMSE of every controller on the rig's robustness and fault scenarios and on the noisy rig
sinusoid of issue 16, with one pamctl binary: the table docs/rig-robustness.md quotes, and the
before/after check of a change (run it with the old and the new build, then --diff).

  python3 scripts/robustness-table.py [--pamctl BIN] [--jobs N] [--drive MODE] [--types A,B] --json OUT.json
  python3 scripts/robustness-table.py --diff OLD.json NEW.json [--limit 0.10]

Each case is `pamctl run CASE --controller TYPE --no-plots -q` into a temporary folder; the
cell is RMSE joint 1 / joint 2 [rad] over the scenario's metrics window, with the safe-state
time for the fault scenarios; the JSON also keeps the command's total variation TV(u) [V] and
high-frequency ratio HFR(u) per joint (the chattering measures). --drive MODE (volts, observer,
inverse) reruns every case with every type's controller.drive set to MODE, and for volts and
observer with sensors.pressure false (encoders only): the inverse drive's scenarios, the
paper's sensing (issue 18). --diff prints both tables side by side and exits 1 when a
controller other than those named by --except got worse than --limit (relative, either joint)
on any case."""
import argparse, concurrent.futures as cf, json, os, subprocess, sys, tempfile

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TYPES = ["smc", "ctc", "pid", "fsmc", "sofsmc", "asofsmc", "fcmac-smc", "sta", "eafsmc"]
SINUSOID = """name: rig-sinusoid-{tag}
description: The rig's slow sinusoid of issue 16 with angle noise sigma = {noise} rad.
plant: {{type: pam-rig}}
reference: {{type: sinusoid, amplitude: [0.6, 0.6], frequency: [0.1, 0.13]}}
sensors: {{noise_std: {noise}}}
controller: {{type: eafsmc}}
simulation: {{duration: 60}}
metrics: {{from: 10}}
"""


def with_drive(src, dst, drive):
    """A copy of scenario src at dst whose every controller type drives the rig with `drive`."""
    with open(src) as fh:
        doc = yaml.safe_load(fh)
    if drive in ("volts", "observer"):
        doc.setdefault("sensors", {})["pressure"] = False
    doc.setdefault("controller", {})["drive"] = drive
    ctrls = doc.setdefault("controllers", {})
    for t in TYPES:
        ctrls.setdefault(t, {})
        ctrls[t]["drive"] = drive
    with open(dst, "w") as fh:
        yaml.safe_dump(doc, fh, sort_keys=False)


def cases(tmp, drive=None):
    out = {}
    for d in ("robustness", "faults"):
        for f in sorted(os.listdir(os.path.join(ROOT, "scenarios", d))):
            if f.endswith(".yaml"):
                out[f"{d}/{f[:-5]}"] = os.path.join(ROOT, "scenarios", d, f)
    for tag, noise in (("0", "0"), ("1.15counts", "5.0e-4"), ("3counts", "1.31e-3")):
        p = os.path.join(tmp, f"sinusoid-{tag}.yaml")
        with open(p, "w") as fh:
            fh.write(SINUSOID.format(tag=tag, noise=noise))
        out[f"sinusoid/sigma-{tag}"] = p
    if drive:
        for case, path in list(out.items()):
            dst = os.path.join(tmp, "drive-" + case.replace("/", "_") + ".yaml")
            with_drive(path, dst, drive)
            out[case] = dst
    return out


def run_one(binary, tmp, case, path, ctrl):
    out = os.path.join(tmp, "out", case.replace("/", "_"), ctrl)
    r = subprocess.run([binary, "run", path, "--controller", ctrl, "-o", out, "--no-plots", "-q"],
                       capture_output=True, text=True)
    try:
        with open(os.path.join(out, "metrics.json")) as fh:
            m = json.load(fh)
    except OSError:
        return case, ctrl, {"status": "aborted", "exit": r.returncode, "error": r.stderr.strip()[-300:]}
    sv = m.get("supervisor", {})
    return case, ctrl, {"status": m.get("status", "ok"), "rmse": [j["rmse_rad"] for j in m["joints"]],
                        "tv": [j["total_variation"] for j in m["joints"]],
                        "hfr": [j["hf_ratio"] for j in m["joints"]],
                        "safe_state_s": sv.get("safe_state_time_s") if sv.get("safe_state") else None}


def measure(args):
    with tempfile.TemporaryDirectory(prefix="pamctl-robustness-") as tmp:
        cs = cases(tmp, args.drive)
        jobs = [(c, p, t) for c, p in cs.items() for t in TYPES]
        res = {}
        with cf.ThreadPoolExecutor(args.jobs) as ex:
            for case, ctrl, m in ex.map(lambda j: run_one(args.pamctl, tmp, *j), jobs):
                res.setdefault(case, {})[ctrl] = m
    with open(args.json, "w") as fh:
        json.dump(res, fh, indent=1, sort_keys=True)
    print(table(res))


def cell(m):
    if m is None:
        return "—"
    if "rmse" not in m:
        return m["status"]
    s = " / ".join(f"{v:.3g}" for v in m["rmse"])
    return s + (f" (safe {m['safe_state_s']:.2f} s)" if m.get("safe_state_s") is not None else "")


def table(res, old=None):
    lines = ["| case | " + " | ".join(TYPES) + " |", "|---" * (len(TYPES) + 1) + "|"]
    for case in sorted(res):
        row = []
        for t in TYPES:
            new = cell(res[case].get(t))
            if old is not None and cell(old.get(case, {}).get(t)) != new:
                new = cell(old.get(case, {}).get(t)) + " → " + new
            row.append(new)
        lines.append(f"| {case} | " + " | ".join(row) + " |")
    return "\n".join(lines)


def diff(args):
    old, new = (json.load(open(p)) for p in args.diff)
    print(table(new, old))
    worse = []
    for case in sorted(new):
        for t in TYPES:
            a, b = old.get(case, {}).get(t), new[case].get(t)
            if t in args.except_ or a is None or b is None:
                continue
            if ("rmse" in a) != ("rmse" in b):
                worse.append(f"{t} on {case}: {cell(a)} → {cell(b)}")
                continue
            if "rmse" in a and any(y > (1 + args.limit) * x for x, y in zip(a["rmse"], b["rmse"])):
                worse.append(f"{t} on {case}: {cell(a)} → {cell(b)}")
    print()
    if worse:
        print(f"worse by more than {args.limit:.0%}:\n  " + "\n  ".join(worse))
        sys.exit(1)
    print(f"no controller outside {args.except_ or '-'} worse by more than {args.limit:.0%} on any case")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pamctl", default=os.path.join(ROOT, "build", "pamctl"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json")
    ap.add_argument("--drive", choices=["volts", "observer", "inverse"], help="every type's controller.drive")
    ap.add_argument("--types", help="comma-separated controller types (default: all)")
    ap.add_argument("--diff", nargs=2, metavar=("OLD", "NEW"))
    ap.add_argument("--limit", type=float, default=0.10)
    ap.add_argument("--except", dest="except_", default="", help="comma-separated types exempt from --limit")
    a = ap.parse_args()
    a.except_ = [t for t in a.except_.split(",") if t]
    if a.types:
        TYPES[:] = [t for t in a.types.split(",") if t]
    if a.diff:
        diff(a)
    elif a.json:
        measure(a)
    else:
        ap.error("give --json OUT or --diff OLD NEW")
