#!/usr/bin/env bash
# Runs every benchmark one after the other (never two at once: they time each
# other otherwise) and keeps each one's output in benchmarks/results/.
# Usage: benchmarks/run_all.sh [name ...]   (default: all, in the order below)
set -u
cd "$(dirname "$0")/.."
mkdir -p benchmarks/results
PY=.venv/bin/python
export MPLBACKEND=Agg PYTHONUNBUFFERED=1
declare -A CMD=(
  [overhead]="benchmarks/bench_solver_overhead.py"
  [gradient_single]="benchmarks/bench_gradient.py --mode single"
  [gradient_batched]="benchmarks/bench_gradient.py --mode batched"
  [gradient_reverse]="benchmarks/bench_gradient.py --mode reverse-options"
  [gradient_batched_reverse]="benchmarks/bench_gradient.py --mode batched --only reverse"
  [sweep_vs_scipy]="benchmarks/bench_sweep_vs_scipy.py"
  [devices]="benchmarks/bench_devices.py"
  [devices_threads_off]="benchmarks/bench_devices.py --threads off"
  [startup]="benchmarks/bench_startup.py"
  [solver_options]="benchmarks/bench_solver_options.py"
  [chunks]="benchmarks/bench_chunks_sorting.py --part chunks"
  [sorting]="benchmarks/bench_chunks_sorting.py --part sorting"
  [lane_refill]="benchmarks/bench_lane_refill.py --float32"
)
ORDER=(overhead gradient_single gradient_batched gradient_reverse sweep_vs_scipy devices
       devices_threads_off startup solver_options chunks sorting lane_refill)
[ $# -gt 0 ] && ORDER=("$@")
for name in "${ORDER[@]}"; do
  echo "=== $name: ${CMD[$name]}"
  start=$(date +%s)
  # shellcheck disable=SC2086
  $PY ${CMD[$name]} 2>&1 | grep --line-buffered -v '^W[0-9]\{4\} ' | tee "benchmarks/results/$name.txt"
  echo "(${name}: $(( $(date +%s) - start )) s)" | tee -a "benchmarks/results/$name.txt"
done
