"""The Python example law in a campaign and a tuning (examples/python-law/README.md).

    python3 studies.py [OUT]     # OUT defaults to results/python-law

The campaign runs in 2 shards, each in its own Python process (a Python law takes the GIL per
sample, so threads of one process would take turns; processes each have their own), joined by
pamctl.campaign_merge. The tuning then tunes the law's kp and kd (tuning.yaml).
"""

import os
import pathlib
import subprocess
import sys

import pamctl

from pd_gravity import PdGravity

HERE = pathlib.Path(__file__).resolve().parent


def shard(i, n, out):
    return pamctl.campaign(HERE / "campaign.yaml", law=PdGravity, out=out, shard=f"{i}/{n}", plots=False,
                           force=True)


def main(out):
    out = pathlib.Path(out)
    shards = 2
    procs = [subprocess.Popen([sys.executable, __file__, "--shard", f"{i}/{shards}", str(out / f"shard-{i}")])
             for i in range(shards)]
    if any(p.wait() != 0 for p in procs):
        sys.exit("a campaign shard failed")
    merged = pamctl.campaign_merge([out / f"shard-{i}" for i in range(shards)], out / "campaign", law=PdGravity,
                                   force=True)
    print(f"campaign: {merged['done']} runs, {merged['failed']} failed, in {merged['out']}")
    print(merged["table"])
    tuned = pamctl.tune(HERE / "tuning.yaml", law=PdGravity, out=out / "tune", force=True, plots=False)
    print(f"tune: best objective {tuned['best']:.5f} after {tuned['evaluations']} evaluations; "
          f"kp = {tuned['tuned']['kp']:.1f}, kd = {tuned['tuned']['kd']:.1f} (tuned.yaml in {tuned['out']})")


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--shard":
        i, n = (int(x) for x in sys.argv[2].split("/"))
        shard(i, n, sys.argv[3])
    else:
        main(sys.argv[1] if len(sys.argv) > 1 else os.path.join("results", "python-law"))
