#!/usr/bin/env bash
# Train every lite network and the paper's comparison runs on this machine's CPU, then write the
# results page. Each command resumes its run folder, so this script can be stopped and restarted at
# any point. Run from the repository root; RAYON_NUM_THREADS=1 keeps one core free.
set -euo pipefail
cd "$(dirname "$0")/.."
T="cargo run --release -q -p tograsp-train --bin tograsp-train --"
$T ien --steps 20000 --out runs/ien-lite                 # shipped: static/models/ien-lite.bpk
$T evaluator --steps 6000 --out runs/evaluator-lite      # shipped: static/models/evaluator-lite.bpk
$T affordance --steps 3000 --out runs/affordance-lite    # shipped: static/models/affordance-lite.bpk
$T cvae --steps 6000 --out runs/cvae-lite                # Baseline1's generator
# The affordance ablation at equal steps (keep a copy of the full network's step-500 checkpoint as
# runs/affordance-lite-500/affordance.bpk while it trains).
$T affordance --streams point --steps 500 --out runs/affordance-point
$T affordance --streams point,edge --steps 500 --out runs/affordance-point-edge
# The latent-length sweep.
for L in 1 2 4 8; do $T ien --latent "$L" --steps 1000 --out "runs/ien-latent-$L"; done
$T report    # docs/results.md, docs/results-methods.csv, docs/img/latent-sweep.png
