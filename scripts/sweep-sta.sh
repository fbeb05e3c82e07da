#!/usr/bin/env bash
# The super-twisting gain sweep behind sta's defaults (docs/paper.md, after Table 2): paper-steps
# with k1 in {5, 10, 20, 40} x (1, 1/2) and k2 in {10, 50, 100, 300, 1000} x (1, 1/2), one run
# each; prints RMSE, max |e|, TV(tau) and HFR(tau) per joint over the metrics window (t >= 2 s).
#
#   bash scripts/sweep-sta.sh        (build ./build/pamctl first)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=./build/pamctl
[ -x "$bin" ] || { echo "sweep-sta: build ./build/pamctl first" >&2; exit 2; }
work=$(mktemp -d /tmp/pamctl-sweep-sta.XXXXXX)
trap 'rm -rf "$work"' EXIT
printf '%-6s %-6s %-20s %-20s %-16s %s\n' k1 k2 "RMSE j1/j2 [rad]" "max|e| j1/j2 [rad]" "TV j1/j2 [N m]" "HFR j1/j2"
for k1 in 5 10 20 40; do
  for k2 in 10 50 100 300 1000; do
    name="sta-k1-$k1-k2-$k2"
    printf 'name: %s\ncontroller: {type: sta, k1: [%s, %s], k2: [%s, %s]}\n' "$name" "$k1" \
      "$(python3 -c "print($k1/2)")" "$k2" "$(python3 -c "print($k2/2)")" >"$work/$name.yaml"
    "$bin" run "$work/$name.yaml" --no-plots -q -o "$work/$name" >/dev/null
    python3 - "$work/$name/metrics.json" "$k1" "$k2" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
j = d["joints"]
f = lambda k, fmt: "/".join(format(x[k], fmt) for x in j)
print(f"{sys.argv[2]:<6} {sys.argv[3]:<6} {f('rmse_rad', '.3g'):<20} {f('max_abs_e_rad', '.3g'):<20} "
      f"{f('total_variation', '.0f'):<16} {f('hf_ratio', '.2f')}")
PY
  done
done
