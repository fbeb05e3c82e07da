#!/usr/bin/env bash
# Parallel efficiency of `pamctl campaign`, measured side by side in one run on this machine:
# the same campaign with 1 and 2 worker threads, and (when pamctl-mpi is built) with 1 and 2 MPI
# ranks; each result's runs.csv must be the same bytes. Efficiency E = T1 / (2 T2).
#
#   bash scripts/campaign-efficiency.sh [BUILD_DIR] [SAMPLES]     (defaults: build, 6)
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
t1=$(secs "$pamctl" "${common[@]}" --threads 1 -o "$work/t1")
t2=$(secs "$pamctl" "${common[@]}" --threads 2 -o "$work/t2")
cmp "$work/t1/runs.csv" "$work/t2/runs.csv"
runs=$(($(wc -l <"$work/t1/runs.csv") - 1))
printf 'campaign: %d rig runs (%d samples x 9 controllers), %d cores\n' "$runs" "$samples" "$(nproc)"
printf 'threads  1: %7.2f s\nthreads  2: %7.2f s   efficiency %.2f\n' "$t1" "$t2" "$(awk -v a="$t1" -v b="$t2" 'BEGIN { print a / (2 * b) }')"
if [ -x "$mpi_bin" ] && command -v mpirun >/dev/null; then
  mpirun=(mpirun --oversubscribe)
  [ "$(id -u)" -eq 0 ] && mpirun+=(--allow-run-as-root)
  [ -n "${OMPI_MCA_pml:-}" ] || mpirun+=(--mca pml ob1)
  [ -n "${OMPI_MCA_btl:-}" ] || mpirun+=(--mca btl self,vader)
  r1=$(secs "${mpirun[@]}" -np 1 "$mpi_bin" "${common[@]}" -o "$work/r1")
  r2=$(secs "${mpirun[@]}" -np 2 "$mpi_bin" "${common[@]}" -o "$work/r2")
  cmp "$work/t1/runs.csv" "$work/r1/runs.csv"
  cmp "$work/t1/runs.csv" "$work/r2/runs.csv"
  printf 'ranks    1: %7.2f s   (rank 0: dispatcher + 1 worker thread)\nranks    2: %7.2f s   efficiency %.2f\n' \
    "$r1" "$r2" "$(awk -v a="$r1" -v b="$r2" 'BEGIN { print a / (2 * b) }')"
  echo "ranks: ${mpirun[*]}"
else
  echo "ranks: pamctl-mpi not built (libopenmpi-dev missing): MPI not measured"
fi
echo "runs.csv: the same bytes in every configuration"
