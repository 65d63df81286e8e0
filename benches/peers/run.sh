#!/bin/sh
# Side-by-side comparison of clumpdem and LIGGGHTS 3.8 on the hollow-cylinder repose scene
# Builds our side, then runs benches/peers/run.py with the arguments given, e.g.
#   benches/peers/run.sh                                  # 11 spheres, 1 + 1 replicates
#   benches/peers/run.sh --spheres 11,20 --ours-replicates 3 --liggghts-replicates 2
#   benches/peers/run.sh --quick                          # 0.4 s smoke test
# Installs nothing: without `liggghts` it prints the apt-get command and exits 2.
set -eu
cd "$(dirname "$0")/../.."
if ! command -v liggghts >/dev/null 2>&1; then
    echo "LIGGGHTS 3.8 not found (binary 'liggghts'). Install it yourself with:" >&2
    echo "    apt-get update && apt-get install -y liggghts" >&2
    exit 2
fi
cargo build --release --example peer_scene
exec python3 benches/peers/run.py "$@"
