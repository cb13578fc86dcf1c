#!/usr/bin/env bash
# Train every lite network and the paper's comparison runs on this machine's CPU, then write the
# results page. Each command resumes its run folder, so this script can be stopped and restarted at
# any point. Run from the repository root; RAYON_NUM_THREADS=1 keeps one core free.
set -euo pipefail
cd "$(dirname "$0")/.."
T="cargo run --release -q -p tograsp-train --bin tograsp-train --"
# The shipped networks (copy each run's .bpk to static/models/<name>-lite.bpk).
$T ien --steps 20000 --out runs/ien-lite                 # static/models/ien-lite.bpk
$T evaluator --steps 6000 --out runs/evaluator-lite      # static/models/evaluator-lite.bpk
# The shipped affordance network: 4,250 steps, then 500 steps fine-tuned at half the rate, then 750
# more at 2e-4 (its first 4,250 steps ran before the renderer drew the jitter per view, so a rerun
# now differs). The rate is constant, so the last run's 750th step is the copy that
# tools/affordance-finetune.sh kept at 750 of 1,500.
$T affordance --steps 4250 --out runs/affordance-lite
$T affordance --init runs/affordance-lite/affordance.bpk --lr 5e-4 --steps 500 \
  --out runs/affordance-ft
$T affordance --init runs/affordance-ft/affordance.bpk --lr 2e-4 --steps 750 \
  --out runs/affordance-ft2                              # static/models/affordance-lite.bpk
# Baseline1, the conditional VAE, for the shipped IEN's steps.
$T cvae --steps 20000 --out runs/cvae-lite               # static/models/cvae-lite.bpk
# The ablation and the latent sweep; then the page.
bash tools/train-report-runs.sh
$T report    # docs/results.md, docs/results-methods.csv, docs/img/latent-sweep.png
