#!/usr/bin/env bash
# Issue 31's hostile cases against a pamctl binary: each case's exit status, wall time, peak RSS
# and what it left behind, as one Markdown table (the closing note's before -> after table is
# this script run on the commit before and after).
#
#   bash scripts/hostile-cases.sh [PAMCTL] [WORK]      (default build/pamctl, a fresh temp folder)
#   PAMCTL_SOURCE=DIR: the checkout whose scenarios/ the cases use (default this one)
#
# Every case runs under `timeout -s INT -k 5` (HOSTILE_TIMEOUT, default 30 s; exit 124 means it
# did not end by itself, 137 that it did not even end on SIGINT and was killed 5 s later) from
# its own empty working folder; the signal cases print the inner command's status on stderr.
# Inputs are made here: a 1 GB sparse file, a 300 MB one-line log and a 380 MB FLL file.
set -uo pipefail
here=${PAMCTL_SOURCE:-$(cd "$(dirname "$0")/.." && pwd)}  # the scenarios used
pamctl=$(realpath "${1:-$here/build/pamctl}")
work=${2:-$(mktemp -d /tmp/pamctl-hostile.XXXXXX)}
limit=${HOSTILE_TIMEOUT:-30}
mkdir -p "$work"
cd "$work" || exit 1

echo "| case | command | exit | wall [s] | peak RSS [MB] | left behind | message |"
echo "|---|---|---:|---:|---:|---|---|"

# case NAME FOLDER CMD...: runs CMD in FOLDER (made empty first) and prints a row.
case_row() {
  local name=$1 dir=$2
  shift 2
  rm -rf "$dir" && mkdir -p "$dir"
  local t0 t1 rc rss
  t0=$(date +%s.%N)
  (cd "$dir" && /usr/bin/time -f "%M" -o "$work/time.txt" timeout -s INT -k 5 "$limit" "$@" >"$work/out.txt" 2>&1)
  rc=$?
  t1=$(date +%s.%N)
  rss=$(tail -1 "$work/time.txt" 2>/dev/null)
  case "$rc" in 124 | 137) rc="$rc (stopped by the timeout)" ;; esac
  local left
  left=$(cd "$dir" && find . -mindepth 1 -maxdepth 3 \( -name '.*tmp-*' -o -name '.*.lock' \) -printf '%P ' 2>/dev/null)
  local msg
  msg=$(grep -m1 -E 'error: |interrupted' "$work/out.txt" | sed "s|$work/||g; s|$here/||g; s/|/\\//g" | cut -c1-120)
  printf '| %s | `%s` | %s | %.2f | %s | %s | %s |\n' "$name" "$(echo "$*" | sed "s|$pamctl|pamctl|g; s|$here/||g; s|$work/||g")" \
    "$rc" "$(echo "$t1 - $t0" | bc)" "$((${rss:-0} / 1024))" "${left:-nothing}" "$msg"
}

# Inputs
cat >campaign-escape.yaml <<EOF
name: ../../etc
base: paper-steps
controllers: [smc]
samples: 1
set: {simulation.duration: 2.5, metrics.from: 2}
EOF
python3 - <<'EOF'
values = ",".join("%.6g" % (0.8 + 0.4 * i / 90000) for i in range(90000))  # under the 1 MiB cap
open("campaign-choice.yaml", "w").write(f"""name: big-choice
base: paper-steps
controllers: [smc]
samples: 1
set: {{simulation.duration: 2.5, metrics.from: 2}}
parameters:
  - path: plant.P1
    choice: [{values}]
""")
open("campaign-linspace.yaml", "w").write("""name: big-grid
base: paper-steps
controllers: [smc]
samples: 1
set: {simulation.duration: 2.5, metrics.from: 2}
parameters:
  - path: plant.P1
    linspace: {from: 0.8, to: 1.2, count: 100000}
""")
EOF
cat >campaign-shards.yaml <<EOF
name: shards
base: paper-steps
controllers: [smc]
samples: 2
seed: 1
set: {simulation.duration: 2.5, metrics.from: 2}
parameters:
  - path: plant.P1
    uniform: [0.9, 1.1]
EOF
mkfifo fifo.csv
truncate -s 1G sparse-1g.csv
head -c 300000000 /dev/zero | tr '\0' '1' | sed 's/1111111111/111111111,/g' >line-300m.csv
"$pamctl" campaign campaign-shards.yaml --shard 0/2 -o sh0 -q --no-plots >/dev/null 2>&1
"$pamctl" campaign campaign-shards.yaml --shard 1/2 -o sh1 -q --no-plots >/dev/null 2>&1
cp -r sh0 sh0-nan && sed -i '2s/,0\.0[0-9e.-]*,/,nan,/' sh0-nan/runs.csv 2>/dev/null
"$pamctl" run "$here/scenarios/paper-eafsmc.yaml" -o cold --no-plots -q >/dev/null 2>&1
mkdir -p warm-terms warm-huge
cp cold/fuzzy/*.fll cold/fuzzy/*.fis warm-terms/ 2>/dev/null
cp cold/fuzzy/*.fll cold/fuzzy/*.fis warm-huge/ 2>/dev/null
python3 - <<'EOF'
import re
# 1e308 as one consequent of F_1
t = open("cold/fuzzy/F_1.fll").read()
t2 = re.sub(r"(term: \S+ Constant )(\S+)", lambda m: m.group(1) + "1e308", t, count=1)
import os
os.makedirs("warm-1e308", exist_ok=True)
for f in os.listdir("cold/fuzzy"):
    if f.endswith((".fll", ".fis")):
        open("warm-1e308/" + f, "w").write(open("cold/fuzzy/" + f).read())
open("warm-1e308/F_1.fll", "w").write(t2)
# 10^7 unused terms in F_1's first input (about 300 MB)
head, sep, rest = t.partition("\n  term: ")
with open("warm-huge/F_1.fll", "w") as f:
    f.write(head + "\n")
    line = "  term: x%d Triangle -1.000 0.000 1.000\n"
    for i in range(0, 10**7, 10000):
        f.write("".join(line % k for k in range(i, i + 10000)))
    f.write("  term: " + rest)
EOF
rm -f warm-terms/F_1.fis warm-1e308/F_1.fis warm-huge/F_1.fis # the FLL is read first

case_row "campaign name ../../etc (no -o)" c1/a/b "$pamctl" campaign ../../../campaign-escape.yaml -q --no-plots
[ -e c1/a/etc ] && echo "|  | (it wrote c1/a/etc, outside results/) | | | | | |"
case_row "scope /dev/zero" c2 "$pamctl" scope /dev/zero --port 0
case_row "scope FIFO" c3 "$pamctl" scope ../fifo.csv --port 0
case_row "scope 1 GB, no newline" c4 "$pamctl" scope ../sparse-1g.csv --port 0
case_row "identify 300 MB one-line log" c5 "$pamctl" identify ../line-300m.csv --params "$here/scenarios/identification/params.yaml" -o id -q
case_row "warm start, 10^7 unused terms" c6 "$pamctl" run "$here/scenarios/paper-eafsmc.yaml" --warm-start ../warm-huge -o r --no-plots -q
case_row "warm start, consequent 1e308" c7 "$pamctl" run "$here/scenarios/paper-eafsmc.yaml" --warm-start ../warm-1e308 -o r --no-plots -q
case_row "campaign choice of 90 000 values" c8 "$pamctl" campaign ../campaign-choice.yaml -o r -q --no-plots
case_row "campaign linspace of 100 000, Ctrl-C after 1 s" c9 bash -c "$pamctl campaign ../campaign-linspace.yaml -o r -q --no-plots --no-worst & p=\$!; sleep 1; kill -INT \$p; wait \$p"
[ -f c9/r/campaign.json ] && echo "|  | (c9/r: $(($(wc -l <c9/r/journal.csv) - 1)) runs kept, resumable) | | | | | |"
case_row "merge sh0 sh1 -o sh0 --force" c10 bash -c "cp -r ../sh0 ../sh1 . && $pamctl campaign merge sh0 sh1 -o sh0 --force -q --no-plots --no-worst; rc=\$?; cmp -s sh0/runs.csv ../sh0/runs.csv || echo 'sh0 REPLACED' >&2; exit \$rc"
grep -q "sh0 REPLACED" "$work/out.txt" && echo "|  | (the input shard sh0 was replaced) | | | | | |"
case_row "merge with rmse nan" c11 "$pamctl" campaign merge ../sh0-nan ../sh1 -o m -q --no-plots --no-worst
# Signals: a scope stopped by Ctrl-C; tune and identify stopped by GNU timeout -s INT, which
# signals the command and then its own process group: two SIGINTs microseconds apart. The exit
# column is pamctl's own status.
case_row "scope, Ctrl-C after 1 s" c12 bash -c "$pamctl scope ../cold --port 0 & p=\$!; sleep 1; kill -INT \$p; wait \$p"
case_row "tune, timeout -s INT 3" c14 bash -c "timeout -s INT --preserve-status 3 $pamctl tune $here/scenarios/tuning/rig-eafsmc.yaml -o r -q --no-plots"
[ -f c14/r/tuning.json ] && grep -q '"complete": false' c14/r/tuning.json && echo "|  | (c14/r: a resumable tuning) | | | | | |"
case_row "identify, timeout -s INT 2" c15 bash -c "$pamctl run $here/scenarios/identification/steps.yaml -o log -q --no-plots >/dev/null; timeout -s INT --preserve-status 2 $pamctl identify log/log.csv --params $here/scenarios/identification/params.yaml -o id -q"
rm -f line-300m.csv sparse-1g.csv
rm -rf warm-huge
echo
echo "(work folder: $work)"
