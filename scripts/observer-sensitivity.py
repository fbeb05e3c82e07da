#!/usr/bin/env python3
"""What a wrong valve conductance does to the encoders-only observer drive (issue 18;
docs/rig-volts.md "Encoders only, volts out"): scenarios/rig-paper-observer.yaml with the
simulated rig's sonic conductance at k x the model's, while the observer keeps believing the
model's (observer_conductance_scale = 1/k), for each controller type and momentum-residual gain.

  python3 scripts/observer-sensitivity.py [--pamctl BIN] [--scales 0.23,0.5,1,2]
      [--types eafsmc,smc,sta,pid] [--momentum 0,20] [--scenario FILE]

Prints one markdown row per (k, gain, type): RMSE joint 1 / 2 [rad] over the scenario's
metrics window, TV(u) [V] and HFR(u) per joint."""
import argparse, json, os, subprocess, sys, tempfile

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pamctl", default=os.path.join(ROOT, "build", "pamctl"))
    ap.add_argument("--scenario", default=os.path.join(ROOT, "scenarios", "rig-paper-observer.yaml"))
    ap.add_argument("--scales", default="0.23,0.5,1,2")
    ap.add_argument("--types", default="eafsmc,smc,sta,pid")
    ap.add_argument("--momentum", default="0")
    a = ap.parse_args()
    with open(a.scenario) as fh:
        base = yaml.safe_load(fh)
    c0 = 2.75e-8
    valve = base.get("plant", {}).get("valve", {})
    c0 = float(valve.get("sonic_conductance", c0))
    print("| rig C / model C | momentum gain [1/s] | controller | RMSE [rad] | TV(u) [V] | HFR(u) |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="pamctl-observer-") as tmp:
        for k in (float(x) for x in a.scales.split(",")):
            for K in (float(x) for x in a.momentum.split(",")):
                for t in a.types.split(","):
                    d = json.loads(json.dumps(base))
                    d.setdefault("plant", {}).setdefault("valve", {})["sonic_conductance"] = c0 * k
                    entry = dict(d.get("controllers", {}).get(t, {}))
                    entry.update({"type": t, "drive": "observer", "observer_conductance_scale": round(1.0 / k, 9),
                                  "observer_momentum_gain": K})
                    d["controller"] = entry
                    d.pop("controllers", None)
                    d["name"] = "observer-sensitivity"
                    p = os.path.join(tmp, "s.yaml")
                    with open(p, "w") as fh:
                        yaml.safe_dump(d, fh, sort_keys=False)
                    out = os.path.join(tmp, f"out-{k}-{K}-{t}")
                    r = subprocess.run([a.pamctl, "run", p, "-o", out, "-q", "--no-plots"], capture_output=True,
                                       text=True)
                    if r.returncode != 0:
                        print(f"| {k:g} | {K:g} | {t} | failed: {r.stderr.strip()[-200:]} | | |")
                        continue
                    with open(os.path.join(out, "metrics.json")) as fh:
                        m = json.load(fh)
                    j = m["joints"]
                    f = lambda key, fmt: " / ".join(fmt % x[key] for x in j)
                    print(f"| {k:g} | {K:g} | {t} | {f('rmse_rad', '%.4f')} | {f('total_variation', '%.0f')} | "
                          f"{f('hf_ratio', '%.2f')} |", flush=True)


if __name__ == "__main__":
    sys.exit(main())
