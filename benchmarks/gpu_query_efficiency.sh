#!/usr/bin/env bash
# The query-efficiency pieces that the 2-core CPU cannot run with 20 seeds, on one GPU, within
# BUDGET_S seconds (experiments/results/query-efficiency/README.md):
#
#   bash benchmarks/gpu_query_efficiency.sh BUDGET_S [PIECE ...]
#
# Pieces, in order (default: all): rl-social_nav (baseline and predilect at 10-200 queries plus
# ppo-true, 20 seeds, paper preset, one sweep), bench-social_nav, bench-reacher (reward bench,
# 20 seeds, budgets 5-400; Reacher's pool from a 200k-step PPO run), rl-reacher (as rl-social_nav
# at 200k steps). rl-ENV-sN runs seeds N to N+19 (default 0). A piece starts only if the time
# left is above its estimate; each piece's folder and log (checkpoints, metrics.jsonl and event
# files left out: metrics.csv holds the same rows) are packed into $OUT as soon as it ends, as
# one .tar.xz, split into 15 MB parts when larger (the device returns at most 8 files of 16 MB).
# PRESET=smoke STEPS=2048 QUERIES=5,20 BUDGETS=5,20 PY=.venv/bin/python checks the queue on a CPU in minutes.
set -u
budget=${1:-570}
shift || true
pieces=${*:-rl-social_nav bench-social_nav bench-reacher rl-reacher}
t0=$(date +%s)
out=${OUT:-runs/out}
mkdir -p "$out" runs/gpu
export PYTHONUNBUFFERED=1 XLA_PYTHON_CLIENT_PREALLOCATE=false
export JAX_COMPILATION_CACHE_DIR=${JAX_COMPILATION_CACHE_DIR:-$PWD/.cache/jax}
left() { echo $(( budget - ($(date +%s) - t0) - 20 )); }
pack() {  # pack PIECE: runs/gpu/PIECE and its log as $OUT/PIECE.tar.xz[.part-aa, -ab, ...]
  mkdir -p "runs/gpu/$1" && mv "$out/$1.log" "runs/gpu/$1/" 2>/dev/null
  tar cJf "$out/$1.tar.xz" --exclude=checkpoints --exclude=metrics.jsonl --exclude=tensorboard \
    -C runs/gpu "$1" 2>/dev/null
  if [ -f "$out/$1.tar.xz" ] && (( $(stat -c %s "$out/$1.tar.xz") > 15000000 )); then
    split -b 15000000 "$out/$1.tar.xz" "$out/$1.tar.xz.part-" && rm "$out/$1.tar.xz"
  fi
}
need() {  # need SECONDS NAME: is there time for the piece?
  if (( $(left) < $1 )); then echo "skip $2: $(left) s left, needs about $1" | tee -a "$out/queue.log"; return 1; fi
}
for piece in $pieces; do
  start=$(date +%s)
  case $piece in
    rl-social_nav*|rl-reacher*)
      env=${piece#rl-}; first=0
      [[ $env == *-s* ]] && { first=${env##*-s}; env=${env%-s*}; }
      need 300 "$piece" || continue
      steps=(); [ "$env" = reacher ] && steps=(--steps 200000); [ -n "${STEPS:-}" ] && steps=(--steps "$STEPS")
      timeout -k 5 $(( $(left) + 5 )) "${PY:-python3}" -u -m predilect_jax.cli sweep --preset "${PRESET:-paper}" --env "$env" \
        --methods baseline,predilect,ppo-true --queries "${QUERIES:-10,25,50,100,200}" --seeds 20 --seed "$first" \
        "${steps[@]}" --out runs/gpu --name "$piece" --checkpoint-every 1000 \
        --time-limit $(( $(left) - 20 )) --quiet > "$out/$piece.log" 2>&1
      rc=$?
      dir=$(ls -d runs/gpu/"$piece"-2* 2>/dev/null | tail -1)  # its dated folder
      [ -n "$dir" ] && mv "$dir" "runs/gpu/$piece" ;;
    bench-social_nav|bench-reacher)
      env=${piece#bench-}; need 120 "$piece" || continue
      steps=(); [ "$env" = reacher ] && steps=(--steps 200000); [ -n "${STEPS:-}" ] && steps=(--steps "$STEPS")
      timeout -k 5 $(( $(left) + 5 )) "${PY:-python3}" -u -m predilect_jax.cli reward-bench --preset "${PRESET:-paper}" --env "$env" \
        --seeds 20 --budgets "${BUDGETS:-5,10,25,50,100,200,400}" "${steps[@]}" --out runs/gpu/"$piece" \
        --pools runs/gpu/pools > "$out/$piece.log" 2>&1
      rc=$? ;;
    *) echo "unknown piece $piece" >> "$out/queue.log"; continue ;;
  esac
  pack "$piece"
  echo "$piece rc=$rc $(( $(date +%s) - start )) s" | tee -a "$out/queue.log"
done
echo "card: $(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null)" >> "$out/queue.log"
cat "$out/queue.log"
