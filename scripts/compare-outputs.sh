#!/usr/bin/env bash
# Proves that a change keeps results byte-identical: builds pamctl at REV (default HEAD~1) in a
# temporary worktree, runs the same scenarios with that build and with ./build/pamctl (build it
# first), and compares every log.csv, log.aborted.csv and config.yaml byte for byte, and
# metrics.json without its timing keys (wall_time_s, controller_median_ns); comparison.csv, which
# repeats the metrics with the step timing, is left out.
#
#   bash scripts/compare-outputs.sh [REV] [--allow-config] [--keep DIR] [--old-bin PAMCTL]
#
# --old-bin PAMCTL uses that binary (built at REV) instead of building REV again. Beside the runs
# and comparisons, the cases cover the whole reproduction (its figures' data, Table 2, the FIS/FLL
# exports), a campaign, a tuning and an identification (their tables and reports).
#
# --allow-config reports config.yaml differences without failing (for a commit that renames or
# adds config keys: list them in the commit message). --keep DIR copies both output trees to
# DIR/old and DIR/new (DIR must not exist), e.g. for `python3 scripts/numeric-diff.py DIR/old
# DIR/new` when a change is not byte-identical. Exit 0 when everything matches.
set -euo pipefail
cd "$(dirname "$0")/.."
rev=HEAD~1
allow_config=0
keep=
old_bin=
while [ $# -gt 0 ]; do
  case "$1" in
    --allow-config) allow_config=1 ;;
    --keep)
      [ $# -ge 2 ] || { echo "compare-outputs: --keep needs a folder" >&2; exit 2; }
      keep=$2
      shift ;;
    --old-bin)
      [ $# -ge 2 ] || { echo "compare-outputs: --old-bin needs a binary" >&2; exit 2; }
      old_bin=$(readlink -f "$2")
      shift ;;
    *) rev="$1" ;;
  esac
  shift
done
[ -z "$keep" ] || [ ! -e "$keep" ] || { echo "compare-outputs: --keep $keep exists" >&2; exit 2; }
root=$(pwd)
new="$root/build/pamctl"
[ -x "$new" ] || { echo "compare-outputs: build ./build/pamctl first" >&2; exit 2; }
work=$(mktemp -d /tmp/pamctl-compare.XXXXXX)
trap 'git -C "$root" worktree remove --force "$work/src" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
if [ -n "$old_bin" ]; then
  old=$old_bin
else
  git worktree add --detach "$work/src" "$rev" >/dev/null 2>&1
  cmake -S "$work/src" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPAMCTL_BUILD_TESTS=OFF \
    -DPAMCTL_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build "$work/build" --target pamctl_cli >/dev/null
  old="$work/build/pamctl"
fi

# The fault scenarios turn the fault diagnosis on (fdi:, issue 34), which REVs before it do not
# read: the stuck-encoder case runs the scenario without it, so that it keeps checking the
# supervisor's limit checks against REV.
grep -v -e '^fdi:' -e '^# The fault diagnosis' scenarios/faults/encoder-stuck.yaml >"$work/encoder-stuck-limit-checks.yaml"
# name | arguments (run from the repository root). REV must know every controller named here
# (sta exists from f95bb0b on; compare an older REV with the list of its time).
cases=(
  "steps-smc|run paper-steps --no-plots"
  "steps-eafsmc|run paper-steps --controller eafsmc --no-plots"
  "eafsmc-tuned|run scenarios/paper-eafsmc.yaml --no-plots"
  "eafsmc-corrected|run scenarios/paper-eafsmc-corrected.yaml --no-plots"
  "eafsmc-literal|run scenarios/paper-eafsmc-literal.yaml --no-plots"
  "ellipse|run paper-ellipse --no-plots"
  "arm3|run scenarios/arm3-eafsmc.yaml --no-plots"
  "fault-stuck|run $work/encoder-stuck-limit-checks.yaml --no-plots"
  "rig-nominal|compare scenarios/robustness/nominal.yaml --controllers smc,eafsmc,fsmc,sofsmc,asofsmc,fcmac-smc,pid,ctc,sta --no-plots"
  "steps-compare|compare paper-steps --controllers smc,fsmc,asofsmc,pid,ctc,eafsmc --no-plots"
  "rig-observer|run scenarios/rig-paper-observer.yaml --no-plots"
  "rig-pressure|run scenarios/rig-pressure-volts.yaml --no-plots"
  "reproduce|reproduce --quiet"
  "campaign|campaign scenarios/campaigns/smoke.yaml --threads 2 --quiet --no-plots"
  "tune|tune scenarios/tuning/smoke.yaml --threads 2 --quiet"
  "ident-train|run scenarios/identification/multisine.yaml --no-plots"
  "identify|identify @ident-train/log.csv --params scenarios/identification/params.yaml --columns scenarios/identification/columns.yaml --no-plots"
)
status=0
# Timing is the one thing two runs of one binary do not repeat: JSON keys wall_time_s and *_ns
# (controller_median_ns, step_median_ns) are dropped at any depth, CSV columns named *_ns
# (table2.csv's step_median_ns), and in Markdown the table columns headed "[ns]" and every line
# that quotes a time in ns (the claims on time cost, whose verdict follows the timing) or the
# study's wall times (report.md's "Simulations, metrics and data files: 5.31 s; ...").
strip_timing() { python3 -c 'import json,sys
def drop(v):
    if isinstance(v,dict): return {k:drop(x) for k,x in v.items() if k!="wall_time_s" and not k.endswith("_ns")}
    if isinstance(v,list): return [drop(x) for x in v]
    return v
print(json.dumps(drop(json.load(open(sys.argv[1]))),indent=1,sort_keys=True))' "$1"; }
strip_md_timing() { python3 -c 'import re,sys
cols=None
for line in open(sys.argv[1],encoding="utf-8"):
    line=line.rstrip("\n")
    if line.startswith("|"):
        cells=re.split(r"(?<!\\)\|",line)
        if cols is None: cols=[i for i,c in enumerate(cells) if "[ns]" in c]
        line="|".join(c for i,c in enumerate(cells) if i not in cols)
    else:
        cols=None
    if re.search(r"[0-9] ns\b",line) or line.startswith("Simulations, metrics and data files:"): continue
    print(line)' "$1"; }
strip_csv_timing() { python3 -c 'import csv,sys
rows=list(csv.reader(open(sys.argv[1],newline="")))
keep=[i for i,h in enumerate(rows[0]) if not h.endswith("_ns")] if rows else []
w=csv.writer(sys.stdout,lineterminator="\n")
for r in rows: w.writerow([r[i] for i in keep if i < len(r)])' "$1"; }
for c in "${cases[@]}"; do
  name=${c%%|*}
  args=${c#*|}
  for side in old new; do
    bin=$old; [ $side = new ] && bin=$new
    # @CASE/ names an earlier case's output, the old side's for both (one input, one path)
    a=${args//@/$work/out/old/}
    # shellcheck disable=SC2086
    "$bin" $a -o "$work/out/$side/$name" >/dev/null 2>&1 || true
  done
  n=0
  while IFS= read -r f; do
    rel=${f#"$work/out/old/$name/"}
    other="$work/out/new/$name/$rel"
    n=$((n + 1))
    if [ ! -f "$other" ]; then echo "MISSING  $name/$rel"; status=1; continue; fi
    case "$rel" in
      *.md)
        if ! cmp -s <(strip_md_timing "$f") <(strip_md_timing "$other"); then echo "DIFFERS  $name/$rel"; status=1; fi ;;
      *table2*.csv)
        if ! cmp -s <(strip_csv_timing "$f") <(strip_csv_timing "$other"); then echo "DIFFERS  $name/$rel"; status=1; fi ;;
      *.json)
        if ! cmp -s <(strip_timing "$f") <(strip_timing "$other"); then echo "DIFFERS  $name/$rel"; status=1; fi ;;
      *config.yaml)
        if ! cmp -s "$f" "$other"; then
          echo "CONFIG   $name/$rel"; diff "$f" "$other" | head -20 || true
          [ $allow_config = 1 ] || status=1
        fi ;;
      *)
        if ! cmp -s "$f" "$other"; then echo "DIFFERS  $name/$rel"; status=1; fi ;;
    esac
  done < <(find "$work/out/old/$name" -type f \( -name '*.csv' -o -name '*.json' -o -name '*.yaml' \
             -o -name '*.fis' -o -name '*.fll' -o -name '*.md' -o -name '*.dat' \) \
             ! -name '.pamctl-result.json' ! -name 'comparison.csv' | sort)
  echo "checked  $name: $n files"
  [ "$n" -gt 0 ] || { echo "NO OUTPUT $name"; status=1; }
done
[ -z "$keep" ] || { mkdir -p "$keep" && cp -r "$work/out/old" "$work/out/new" "$keep/"; }
against=${old_bin:-$rev}
[ $status = 0 ] && echo "compare-outputs: identical to $against" || echo "compare-outputs: differences against $against"
exit $status
