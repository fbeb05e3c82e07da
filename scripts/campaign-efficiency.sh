#!/usr/bin/env bash
# Parallel efficiency of `pamctl campaign`, measured side by side in one run on this machine:
# the same campaign with 1 and 2 worker threads, and (when pamctl-mpi is built) with 1 and 2 MPI
# ranks; each result's runs.csv must be the same bytes. Efficiency E = T1 / (2 T2).
#
#   bash scripts/campaign-efficiency.sh [BUILD_DIR] [SAMPLES] [ROUNDS]     (defaults: build, 6, 3)
#
# The configurations run in turn, ROUNDS times (1 thread, 2 threads, 1 rank, 2 ranks, then again):
# a VM's speed drifts by more than the effect between minutes, so each round's efficiency is of
# neighbouring runs; the script prints every round's and the one of the medians.
#
# The campaign: scenarios/campaigns/rig-robustness.yaml cut to SAMPLES samples (9 controllers
# each), no figures, no worst-run re-runs: only the runs are timed.
#
# MPI on one machine: Open MPI's shared-memory transport (--mca pml ob1 --mca btl self,vader)
# unless OMPI_MCA_pml / OMPI_MCA_btl say otherwise. Its default first probes UCX, which costs
# every rank ~0.25 s at start-up on this VM (mpirun -np 2 pamctl-mpi --version: 0.71-0.78 s
# against 0.45-0.53 s) in T1 and T2 alike: a serial part that is Open MPI's, not the campaign's.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
samples=${2:-6}
pamctl="$build/pamctl"
mpi_bin="$build/pamctl-mpi"
[ -x "$pamctl" ] || { echo "campaign-efficiency: $pamctl not built" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed -e "s/^samples: .*/samples: $samples/" -e "s|^base: ../robustness/nominal.yaml|base: $PWD/scenarios/robustness/nominal.yaml|" \
  scenarios/campaigns/rig-robustness.yaml >"$work/campaign.yaml"

secs() { # label command... : prints the wall time [s] of the command
  local t0 t1
  t0=$(date +%s.%N)
  "$@" >/dev/null 2>"$work/err" || { cat "$work/err" >&2; exit 1; }
  t1=$(date +%s.%N)
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", b - a }' 
}

common=(campaign "$work/campaign.yaml" --no-plots --no-worst -q)
rounds=${3:-3}
mpi=
if [ -x "$mpi_bin" ] && command -v mpirun >/dev/null; then
  mpi=1
  mpirun=(mpirun --oversubscribe)
  [ "$(id -u)" -eq 0 ] && mpirun+=(--allow-run-as-root)
  [ -n "${OMPI_MCA_pml:-}" ] || mpirun+=(--mca pml ob1)
  [ -n "${OMPI_MCA_btl:-}" ] || mpirun+=(--mca btl self,vader)
fi
T1=() T2=() R1=() R2=()
for ((i = 0; i < rounds; i++)); do
  T1+=("$(secs "$pamctl" "${common[@]}" --threads 1 -o "$work/t1-$i")")
  T2+=("$(secs "$pamctl" "${common[@]}" --threads 2 -o "$work/t2-$i")")
  cmp "$work/t1-0/runs.csv" "$work/t1-$i/runs.csv"
  cmp "$work/t1-0/runs.csv" "$work/t2-$i/runs.csv"
  if [ -n "$mpi" ]; then
    R1+=("$(secs "${mpirun[@]}" -np 1 "$mpi_bin" "${common[@]}" -o "$work/r1-$i")")
    R2+=("$(secs "${mpirun[@]}" -np 2 "$mpi_bin" "${common[@]}" -o "$work/r2-$i")")
    cmp "$work/t1-0/runs.csv" "$work/r1-$i/runs.csv"
    cmp "$work/t1-0/runs.csv" "$work/r2-$i/runs.csv"
  fi
done
median() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
report() { # label one-list two-list
  local label=$1 n=$2
  shift 2
  local one=("${@:1:n}") two=("${@:n+1}") per="" k
  for ((k = 0; k < n; k++)); do per+=" $(awk -v a="${one[k]}" -v b="${two[k]}" 'BEGIN { printf "%.2f", a / (2 * b) }')"; done
  local m1 m2
  m1=$(median "${one[@]}")
  m2=$(median "${two[@]}")
  printf '%s 1: %s s (median %.2f)\n%s 2: %s s (median %.2f)   efficiency of the medians %.2f; per round:%s\n' \
    "$label" "${one[*]}" "$m1" "$label" "${two[*]}" "$m2" "$(awk -v a="$m1" -v b="$m2" 'BEGIN { print a / (2 * b) }')" "$per"
}
runs=$(($(wc -l <"$work/t1-0/runs.csv") - 1))
printf 'campaign: %d rig runs (%d samples x 9 controllers), %d cores, %d rounds (load %s)\n' "$runs" "$samples" "$(nproc)" \
  "$rounds" "$(cut -d' ' -f1-3 /proc/loadavg)"
report "threads" "$rounds" "${T1[@]}" "${T2[@]}"
if [ -n "$mpi" ]; then
  report "ranks  " "$rounds" "${R1[@]}" "${R2[@]}"
  echo "ranks: ${mpirun[*]} (rank 0: dispatcher + 1 worker thread at -np 1)"
else
  echo "ranks: pamctl-mpi not built (libopenmpi-dev missing): MPI not measured"
fi
echo "runs.csv: the same bytes in every configuration and round"
