#!/usr/bin/env bash
# What a reader meets: a fresh clone of this repository's HEAD (empty data/, no DVC cache),
# `make setup`, then `make reproduce`, timed. Prints the set-up's seconds, then per stage
# "stage<TAB>seconds<TAB>ran|kept" (kept: DVC found its inputs as dvc.lock records them),
# the whole `make reproduce` from /usr/bin/time, and what the run changed in the clone
# (only times should differ); the logs go beside the clone.
#   usage: benchmarks/time_fresh_clone.sh [CLONE_DIR]
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
clone=${1:-$(mktemp -d)/traversa}
git clone -q "$repo" "$clone"
cd "$clone"
start=$(date +%s)
make setup > ../setup.log 2>&1
printf 'setup\t%s\n' "$(( $(date +%s) - start ))"
start=$(date +%s)
/usr/bin/time -f 'make reproduce: %e s wall, %M KB peak' make reproduce 2>&1 |
  while IFS= read -r line; do printf '%s %s\n' "$(( $(date +%s) - start ))" "$line"; done > ../reproduce.log
python3 - ../reproduce.log <<'EOF'
import re, sys
stages, last = [], None
for line in open(sys.argv[1]):
    t, _, text = line.partition(" ")
    ran = re.match(r"Running stage '(.+)':", text)
    kept = re.match(r"Stage '(.+)' didn't change, skipping", text)
    if ran or kept:
        if last:
            stages.append((*last, int(t)))
        last = ((ran or kept).group(1), "ran" if ran else "kept", int(t))
    if text.startswith("make reproduce:"):
        end = int(t)
        print(text.strip())
if last:
    stages.append((*last, end))
for name, how, t0, t1 in stages:
    print(f"{name}\t{t1 - t0}\t{how}")
EOF
.venv/bin/dvc status
git status --short
