#!/usr/bin/env bash
# The runs docs/results.md measures beside the shipped networks (static/models, Baseline1's VAE
# among them): the affordance ablation (the paper's leave-one-stream-out variants, the full network
# and the full network on coordinates only, all for the same steps and seed) and the latent-length
# sweep. Each run resumes from its folder's checkpoint, so a cut script picks up where it stopped.
# Then:
#   cargo run --release -p tograsp-train --bin tograsp-train -- report
# (Baseline1 is retrained with `tograsp-train cvae --steps 20000 --out runs/cvae-lite`, the shipped
# IEN's steps, and then copied to static/models/cvae-lite.bpk or passed to report with --vae.)
# One thread per run (RAYON_NUM_THREADS=1) leaves the machine's other core free; set it higher on
# a bigger machine, or pass a GPU with TOGRASP_DEVICE=wgpu (a build with `--features wgpu`).
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${RUNS:-runs}
AFFORDANCE_STEPS=${AFFORDANCE_STEPS:-300}
LATENT_STEPS=${LATENT_STEPS:-1000}
DEVICE=${TOGRASP_DEVICE:-flex}
export RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-1}
FEATURES=()
[[ $DEVICE == flex* ]] || FEATURES=(--features wgpu)
cargo build --release -p tograsp-train "${FEATURES[@]}" --bin tograsp-train
T=${CARGO_TARGET_DIR:-target}/release/tograsp-train
train() { echo "== $*"; "$T" --device "$DEVICE" "$@"; }

for l in 1 2 4 8; do
  train ien --latent "$l" --steps "$LATENT_STEPS" --out "$RUNS/ien-latent-$l"
done
train affordance --streams edge,mhsa --steps "$AFFORDANCE_STEPS" --out "$RUNS/affordance-edge-mhsa"
train affordance --streams point,mhsa --steps "$AFFORDANCE_STEPS" --out "$RUNS/affordance-point-mhsa"
train affordance --streams point,edge --steps "$AFFORDANCE_STEPS" --out "$RUNS/affordance-point-edge"
train affordance --streams point,edge,mhsa --steps "$AFFORDANCE_STEPS" --out "$RUNS/affordance-all"
train affordance --streams point,edge,mhsa --coords-only --steps "$AFFORDANCE_STEPS" --out "$RUNS/affordance-coords"
