#!/usr/bin/env bash
# Train every lite network and the paper's comparison runs on this machine's CPU, then write the
# results page. Each command resumes its run folder, so this script can be stopped and restarted at
# any point. Run from the repository root; RAYON_NUM_THREADS=1 keeps one core free.
set -euo pipefail
cd "$(dirname "$0")/.."
T="cargo run --release -q -p tograsp-train --bin tograsp-train --"
# The shipped networks (copy each run's .bpk to static/models/<name>-lite.bpk).
# The shipped IEN (since 2026-12-21, 09:20): 20,000 steps with a pool of 8 latent samples per
# ground truth, 6,000 more with a fresh Adam, 3,000 at a cosine-decaying rate (static/models/pooled-ien),
# then 3,000 at a third of that rate on the ground truths each view can support. The IEN shipped
# before both (static/models/previous-ien) was `ien --steps 20000`.
$T ien --pool 8 --steps 20000 --seed 1 --out runs/ien-pool8
$T ien --init runs/ien-pool8/ien.bpk --pool 8 --steps 6000 --out runs/ft-pool8-perview
$T ien --init runs/ft-pool8-perview/ien.bpk --pool 8 --steps 3000 --lr 1e-3 --lr-schedule cosine \
  --seed 5 --out runs/ien-pool8-cos                      # static/models/pooled-ien/ien-lite.bpk
$T ien --init runs/ien-pool8-cos/ien.bpk --pool 8 --steps 3000 --lr 3e-4 --lr-schedule cosine \
  --visible-truths --seed 6 --out runs/ien-shipped-vis-lr3e4-s6   # static/models/ien-lite.bpk
$T evaluator --steps 20000 --lr 1e-3 --lr-schedule cosine --seed 9 --out runs/evaluator-lite      # static/models/evaluator-lite.bpk
# The shipped affordance network: 4,250 steps, then 500 steps fine-tuned at half the rate, then 750
# more at 2e-4 (its first 4,250 steps ran before the renderer drew the jitter per view, so a rerun
# now differs; the rate is constant, so that run's 750th step is the copy that
# tools/affordance-finetune.sh kept at 750 of 1,500), then 750 with `grasp` labelled only level
# with the pads and the tasks a file leaves unlabelled out of the loss.
$T affordance --steps 4250 --out runs/affordance-lite
$T affordance --init runs/affordance-lite/affordance.bpk --lr 5e-4 --steps 500 \
  --out runs/affordance-ft
$T affordance --init runs/affordance-ft/affordance.bpk --lr 2e-4 --steps 750 \
  --out runs/affordance-ft2
$T affordance --init runs/affordance-ft2/affordance.bpk --label-band-mm 10 --label-band-tasks grasp \
  --mask-unlabelled --unlabel bowl:pour,bowl:contain --lr 2e-4 --steps 750 --seed 12 \
  --out runs/affordance-band10gmb-s12                    # static/models/affordance-lite.bpk
# Baseline1, the conditional VAE, for the shipped IEN's steps.
$T cvae --steps 20000 --out runs/cvae-lite               # static/models/cvae-lite.bpk
# The ablation and the latent sweep; then the page.
bash tools/train-report-runs.sh
$T report    # docs/results.md, docs/results-methods.csv, docs/img/latent-sweep.png
