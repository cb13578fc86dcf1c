#!/usr/bin/env bash
# The runs docs/results.md measures beside the shipped networks (static/models, Baseline1's VAE
# among them): the latent-length sweep (lengths 1, 2, 4, 8, each with LATENT_SEEDS training seeds,
# on the shipped IEN's recipe: a pool of 8 latent samples per ground truth, the rate decaying on a
# cosine to zero at the last step so each run ends settled) and the affordance ablation (the paper's leave-one-stream-out
# variants, the full network and the full network on coordinates only, all for the same steps and
# seed, on one cosine rate over all their steps so that each ends settled). Each run resumes from
# its folder's checkpoint, so a cut script picks up where it stopped; each keeps the arguments it
# was started with (args.txt) and refuses to go on with others, so a folder trained on an older
# recipe is never taken on with a new one.
# Then:
#   cargo run --release -p tograsp-train --bin tograsp-train -- report
# (Baseline1 is retrained with `tograsp-train cvae --steps 20000 --out runs/cvae-lite`, the shipped
# IEN's steps, and then copied to static/models/cvae-lite.bpk or passed to report with --vae.)
#
# The ablation's five runs advance together in stages of STAGE steps: no run starts a stage
# before every run has started the one before, so wherever the script is cut the five stand
# within JOBS stages of each other (one, with JOBS=1), and the report compares them at the last
# stage all of them reached. Each run keeps a copy of its weights at every stage
# (affordance-step<N>.bpk), which the report measures once (curve.csv) and draws as the
# ablation's learning curves. JOBS runs train at once.
#
# Settings (environment):
#   AFFORDANCE_STEPS  the ablation's steps per run (default 4000)
#   STAGE             steps per stage (default 250)
#   LATENT_STEPS      the latent sweep's steps per run (default 6000)
#   LATENT_SEEDS      the latent sweep's training seeds (default "1 2 3"): run ien-latent-<L>-s<seed>
#   SKIP_ABLATION     1: train the latent sweep alone
#   JOBS              runs training at once (default 1)
#   RAYON_NUM_THREADS threads per run (default 1: JOBS=2 then fills a 2-core machine)
#   TOGRASP_DEVICE    flex (default) or wgpu (builds with `--features wgpu`)
#   TOGRASP_TRAINER   a tograsp-train binary to use instead of building the release one
#   GLIBC_TUNABLES    tograsp-train adds huge pages and its heap settings to it itself
#                     (wasm_core/src/hugepages.rs); a tunable named here is kept as set
#   RUNS              where the run folders go (default runs)
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${RUNS:-runs}
AFFORDANCE_STEPS=${AFFORDANCE_STEPS:-4000}
STAGE=${STAGE:-250}
LATENT_STEPS=${LATENT_STEPS:-6000}
LATENT_SEEDS=${LATENT_SEEDS:-1 2 3}
JOBS=${JOBS:-1}
DEVICE=${TOGRASP_DEVICE:-flex}
export RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-1}
if [[ -n ${TOGRASP_TRAINER:-} ]]; then
  T=$TOGRASP_TRAINER
else
  FEATURES=()
  [[ $DEVICE == flex* ]] || FEATURES=(--features wgpu)
  cargo build --release -p tograsp-train "${FEATURES[@]}" --bin tograsp-train
  T=${CARGO_TARGET_DIR:-target}/release/tograsp-train
fi
export T DEVICE RUNS

# The step run `name`'s checkpoint is at (nothing when it has none).
step_of() { grep -so '"step":[0-9]*' "$RUNS/$1/state.json" | cut -d: -f2; }
# Whether run `name`'s checkpoint is exactly at step `steps`.
at_step() { [[ $(step_of "$1") == "$2" ]]; }
# Whether run `name`'s checkpoint is at step `steps` or beyond (a cut stage can leave one past it).
reached() { local s; s=$(step_of "$1"); [[ -n $s ]] && ((s >= $2)); }
export -f step_of at_step reached

# One run to `steps`: name, steps, then its training arguments; its output goes to its log.
train() {
  local name=$1 steps=$2
  shift 2
  mkdir -p "$RUNS/$name"
  if reached "$name" "$steps"; then
    echo "== $name is at step $steps or beyond"
    return 0
  fi
  local args="$RUNS/$name/args.txt"
  if [[ -e $args ]]; then
    local started
    started=$(cat "$args")
    [[ $started == "$*" ]] ||
      { echo "!! $name was started with \"$started\", not \"$*\": move $RUNS/$name aside"; return 1; }
  elif [[ -n $(step_of "$name") ]]; then
    echo "!! $name has a checkpoint but no args.txt (an older recipe?): move $RUNS/$name aside"
    return 1
  else
    echo "$*" > "$args"
  fi
  echo "== $name to step $steps"
  "$T" --device "$DEVICE" "$@" --steps "$steps" --out "$RUNS/$name" >> "$RUNS/$name/train.log" 2>&1 ||
    { echo "!! $name failed at step $steps: see $RUNS/$name/train.log"; return 1; }
}
export -f train

# An ablation run to `steps`, then a copy of its weights at that stage.
stage() {
  local name=$1 steps=$2
  train "$@" || return 1
  local w="$RUNS/$name/affordance.bpk" copy="$RUNS/$name/affordance-step$steps.bpk"
  if [[ ! -e $copy ]] && at_step "$name" "$steps"; then
    cp "$w" "$copy.part" && mv "$copy.part" "$copy"
  fi
}
export -f stage

# Seed by seed, so that a cut sweep has every length at its first seeds.
SWEEP=()
for seed in $LATENT_SEEDS; do
  for l in 1 2 4 8; do
    SWEEP+=("ien-latent-$l-s$seed|ien --latent $l --seed $seed --pool 8 --lr-schedule cosine")
  done
done
echo "== the latent sweep to step $LATENT_STEPS ($JOBS at once)"
printf '%s\n' "${SWEEP[@]}" |
  STEPS=$LATENT_STEPS xargs -d '\n' -P "$JOBS" -I{} bash -c \
    'IFS="|" read -r name args <<< "$1"; read -ra a <<< "$args"; train "$name" "$STEPS" "${a[@]}"' _ {}
[[ ${SKIP_ABLATION:-0} == 1 ]] && { echo "== done (the sweep alone): $(date)"; exit 0; }

# One cosine over all AFFORDANCE_STEPS, though each stage's command trains only to its stage.
RATE="--lr-schedule cosine --lr-horizon $AFFORDANCE_STEPS"
ABLATION=(
  "affordance-edge-mhsa|affordance --streams edge,mhsa $RATE"
  "affordance-point-mhsa|affordance --streams point,mhsa $RATE"
  "affordance-point-edge|affordance --streams point,edge $RATE"
  "affordance-all|affordance --streams point,edge,mhsa $RATE"
  "affordance-coords|affordance --streams point,edge,mhsa --coords-only $RATE"
)
# The queue holds every run's every stage, stage by stage, and JOBS workers take it in order, so
# a worker that finishes early takes the next run's stage rather than idling until the slowest
# run of its stage is done. A run's stage waits for that run's previous one (a lock per run) and
# refuses to start if it failed; the other runs go on.
QUEUE=()
prev=0
while ((prev < AFFORDANCE_STEPS)); do
  target=$((prev + STAGE > AFFORDANCE_STEPS ? AFFORDANCE_STEPS : prev + STAGE))
  for run in "${ABLATION[@]}"; do QUEUE+=("$prev|$target|$run"); done
  prev=$target
done
echo "== the ablation to step $AFFORDANCE_STEPS in stages of $STAGE ($JOBS at once)"
printf '%s\n' "${QUEUE[@]}" |
  xargs -d '\n' -P "$JOBS" -I{} bash -c '
    IFS="|" read -r prev target name args <<< "$1"
    read -ra a <<< "$args"
    mkdir -p "$RUNS/$name"
    exec {lock}> "$RUNS/$name/.stage.lock"
    flock "$lock"
    if ((prev > 0)) && ! reached "$name" "$prev"; then
      echo "!! $name is not at step $prev, so it does not train to $target (see above)"
      exit 1
    fi
    stage "$name" "$target" "${a[@]}"' _ {}
echo "== done: $(date)"
