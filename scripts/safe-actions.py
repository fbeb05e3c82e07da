#!/usr/bin/env python3
"""The safe actions measured (docs/fault-diagnosis.md "Safe actions"): every fault scenario
(scenarios/faults/*.yaml) x every safe action (hold, vent, equalise) x the controllers eafsmc,
smc, sta, with one pamctl binary. Each case is `pamctl run CASE --controller C --no-plots -q`
into a temporary folder, with `fdi.safe_action` set to the action for every component; the cell
is the largest |q_j(t) - q_j(t_s)| over both joints and t_s <= t <= t_s + 2 s [mrad], t_s the
safe-state time of metrics.json, q the true angles of log.csv (q1, q2). The summary picks, per
isolated component, the action with the smallest worst case over the scenarios and controllers
that isolated it (ties: hold).

  python3 scripts/safe-actions.py [--pamctl BIN] [--jobs N] [--json OUT.json]
"""
import argparse, concurrent.futures as cf, csv, glob, json, os, subprocess, sys, tempfile

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ACTIONS = ["hold", "vent", "equalise"]
CONTROLLERS = ["eafsmc", "smc", "sta"]
COMPONENTS = ["encoder", "valve", "muscle", "supply", "coupling"]
WINDOW = 2.0


def run_case(pamctl, scenario, action, ctrl, tmp):
    with open(scenario) as fh:
        doc = yaml.safe_load(fh)
    fdi = doc.setdefault("fdi", {})
    fdi["safe_action"] = {c: action for c in COMPONENTS}
    stem = os.path.splitext(os.path.basename(scenario))[0]
    case = os.path.join(tmp, f"{stem}-{action}-{ctrl}")
    os.makedirs(case, exist_ok=True)
    path = os.path.join(case, "scenario.yaml")
    with open(path, "w") as fh:
        yaml.safe_dump(doc, fh, sort_keys=False)
    out = os.path.join(case, "out")
    subprocess.run([pamctl, "run", path, "--controller", ctrl, "-o", out, "--no-plots", "-q"], check=True,
                   stdout=subprocess.DEVNULL)
    (run_dir,) = [os.path.dirname(p) for p in glob.glob(os.path.join(out, "**", "metrics.json"), recursive=True)]
    with open(os.path.join(run_dir, "metrics.json")) as fh:
        m = json.load(fh)
    sup, fd = m["supervisor"], m.get("fdi", {})
    res = {"scenario": stem, "action": action, "controller": ctrl, "safe_state": sup["safe_state"],
           "fault": sup["fault"], "component": fd.get("component") or ("limit check" if sup["safe_state"] else "")}
    if not sup["safe_state"]:
        return res
    ts = sup["safe_state_time_s"]
    res["safe_state_time_s"] = ts
    q0, peak = None, 0.0
    with open(os.path.join(run_dir, "log.csv")) as fh:
        for row in csv.DictReader(fh):
            t = float(row["t"])
            if t < ts - 1e-9:
                continue
            if t > ts + WINDOW + 1e-9:
                break
            q = (float(row["q1"]), float(row["q2"]))
            if q0 is None:
                q0 = q
            peak = max(peak, *(abs(a - b) for a, b in zip(q, q0)))
    res["peak_mrad"] = 1e3 * peak
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pamctl", default=os.path.join(ROOT, "build", "pamctl"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json")
    a = ap.parse_args()
    scenarios = sorted(glob.glob(os.path.join(ROOT, "scenarios", "faults", "*.yaml")))
    with tempfile.TemporaryDirectory() as tmp, cf.ThreadPoolExecutor(a.jobs) as pool:
        jobs = [pool.submit(run_case, a.pamctl, s, act, c, tmp) for s in scenarios for act in ACTIONS
                for c in CONTROLLERS]
        rows = [j.result() for j in jobs]
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    cell = {(r["scenario"], r["action"], r["controller"]): r for r in rows}
    print("| fault | isolated as (eafsmc / smc / sta) | " +
          " | ".join(f"{act} {c}" for act in ACTIONS for c in CONTROLLERS) + " |")
    print("|---|---|" + "---:|" * (len(ACTIONS) * len(CONTROLLERS)))
    worst = {}
    for s in scenarios:
        stem = os.path.splitext(os.path.basename(s))[0]
        named = " / ".join(cell[(stem, "hold", c)]["component"] or "none" for c in CONTROLLERS)
        vals = []
        for act in ACTIONS:
            for c in CONTROLLERS:
                r = cell[(stem, act, c)]
                vals.append(f"{r['peak_mrad']:.1f}" if "peak_mrad" in r else "-")
                comp = r["component"].replace("muscle-agonist", "muscle").replace("muscle-antagonist", "muscle")
                if "peak_mrad" in r and comp in COMPONENTS:
                    worst.setdefault(comp, {}).setdefault(act, []).append(r["peak_mrad"])
        print(f"| {stem} | {named} | " + " | ".join(vals) + " |")
    print("\nper isolated component: the worst case [mrad] over its runs (and the mean), per action")
    for comp in COMPONENTS:
        if comp not in worst:
            print(f"  {comp}: never isolated")
            continue
        w = {act: max(v) for act, v in worst[comp].items()}
        mean = {act: sum(v) / len(v) for act, v in worst[comp].items()}
        best = min(ACTIONS, key=lambda act: (w.get(act, float("inf")), ACTIONS.index(act)))
        print(f"  {comp} ({len(worst[comp]['hold'])} runs): " +
              ", ".join(f"{act} {w[act]:.1f} (mean {mean[act]:.1f})" for act in ACTIONS if act in w) + f" -> {best}")


if __name__ == "__main__":
    sys.exit(main())
