#!/usr/bin/env bash
# Fine-tune the shipped affordance network on views with per-view render noise, keeping a copy of
# the weights every STAGE steps and measuring each copy on the test split (eval-affordance: AP,
# AUC, aIOU) and on the real captures (eval-real: the mug handles). Picks up where it stopped: the
# run folder resumes and copies already measured are skipped. Usage:
#   LR=2e-4 STEPS=1500 STAGE=250 OUT=runs/affordance-ft2 bash tools/affordance-finetune.sh
# The table lands in $OUT/stages.md; ship a copy with
#   cp $OUT/affordance-<step>.bpk static/models/affordance-lite.bpk
set -euo pipefail
cd "$(dirname "$0")/.."
LR=${LR:-2e-4}
STEPS=${STEPS:-1500}
STAGE=${STAGE:-250}
OUT=${OUT:-runs/affordance-ft2}
INIT=${INIT:-static/models/affordance-lite.bpk}
cargo build --release -p tograsp-train --bin tograsp-train
T=${CARGO_TARGET_DIR:-target}/release/tograsp-train
mkdir -p "$OUT"
[[ -f $OUT/stages.md ]] || printf '| steps | test split | real captures: best grasp on the handle (S_F) | handle heat AUC |\n|---|---|---|---|\n' >"$OUT/stages.md"
for ((s = STAGE; s <= STEPS; s += STAGE)); do
  snap=$OUT/affordance-$s.bpk
  if [[ ! -f $snap ]]; then
    echo "== training to step $s"
    "$T" affordance --init "$INIT" --lr "$LR" --steps "$s" --out "$OUT"
    cp "$OUT/affordance.bpk" "$snap"
  fi
  grep -q "^| $s |" "$OUT/stages.md" && continue
  echo "== measuring step $s"
  tmp=$(mktemp -d)
  cp static/models/ien-lite.bpk static/models/evaluator-lite.bpk "$tmp/"
  cp "$snap" "$tmp/affordance-lite.bpk"   # eval-real reads the shipped names
  cp "$snap" "$tmp/affordance.bpk"        # eval-affordance reads a run folder's
  split=$("$T" eval-affordance --out "$tmp" --views 3 2>/dev/null | head -n1 | sed 's/.*): //')
  real=$("$T" eval-real --models "$tmp" | tail -n +3)
  best=$(awk -F'|' '{split($6, a, " / "); printf "%s %s; ", $2, a[1]}' <<<"$real")
  auc=$(awk -F'|' '{printf "%s %s; ", $2, $9}' <<<"$real")
  printf '| %s | %s | %s | %s |\n' "$s" "$split" "$best" "$auc" >>"$OUT/stages.md"
  rm -rf "$tmp"
  tail -n1 "$OUT/stages.md"
done
