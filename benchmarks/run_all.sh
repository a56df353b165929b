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
  [engine]="benchmarks/bench_engine.py"
  [startup]="benchmarks/bench_startup.py"
  [gradients]="benchmarks/bench_gradients.py"
  [commands]="benchmarks/bench_commands.py"
)
ORDER=(engine startup gradients commands)
[ $# -gt 0 ] && ORDER=("$@")
for name in "${ORDER[@]}"; do
  echo "=== $name: ${CMD[$name]}"
  start=$(date +%s)
  # shellcheck disable=SC2086
  $PY ${CMD[$name]} 2>&1 | grep --line-buffered -v '^W[0-9]\{4\} ' | tee "benchmarks/results/$name.txt"
  echo "(${name}: $(( $(date +%s) - start )) s)" | tee -a "benchmarks/results/$name.txt"
done
