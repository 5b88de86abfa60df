#!/usr/bin/env bash
# Wall time of every pipeline stage, run one at a time in dvc.yaml's order (a stage that
# is up to date takes seconds), then a full `dvc repro` to confirm nothing is left.
# Prints "stage<TAB>seconds" lines.   usage: benchmarks/time_stages.sh [--force]
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$PWD/.venv/bin:$PATH"
force=${1:-}
for stage in $(python -c "import yaml; print(' '.join(yaml.safe_load(open('dvc.yaml'))['stages']))"); do
  start=$(date +%s)
  dvc repro -s $force "$stage" > /dev/null
  printf '%s\t%s\n' "$stage" "$(( $(date +%s) - start ))"
done
dvc repro > /dev/null && dvc status
