#!/usr/bin/env bash
# One piece of the ceiling table (experiments/results/ceiling/README.md) on one GPU: baseline
# and predilect at 25, 100 and 400 queries plus ppo-true, 20 seeds, paper preset, one sweep,
# packed into $OUT/NAME.tar.xz (checkpoints, metrics.jsonl and event files left out; in parts
# when larger than 14 MB).
#
#   bash experiments/ceiling_gpu.sh BUDGET_S NAME ENV FIRST_SEED [sweep options, e.g. --grid ...]
#
# Reacher runs 200k env steps (as the committed query-efficiency curves), the other envs their
# preset's. METHODS, QUERIES, SEEDS, STEPS, PRESET and PY override; PRESET=smoke STEPS=2048 SEEDS=2
# QUERIES=5,10 PY=.venv/bin/python checks it on a CPU in a minute.
set -u
budget=$1; name=$2; env=$3; first=$4; shift 4
t0=$(date +%s)
out=${OUT:-runs/out}
mkdir -p "$out" runs/gpu
export PYTHONUNBUFFERED=1 XLA_PYTHON_CLIENT_PREALLOCATE=false
export JAX_COMPILATION_CACHE_DIR=${JAX_COMPILATION_CACHE_DIR:-$PWD/.cache/jax}
steps=(); [ "$env" = reacher ] && steps=(--steps 200000); [ -n "${STEPS:-}" ] && steps=(--steps "$STEPS")
timeout -k 5 $(( budget + 5 )) "${PY:-python3}" -u -m predilect_jax.cli sweep --preset "${PRESET:-paper}" \
  --env "$env" --methods "${METHODS:-baseline,predilect,ppo-true}" --queries "${QUERIES:-25,100,400}" \
  --seeds "${SEEDS:-20}" --seed "$first" "${steps[@]}" --out runs/gpu --name "$name" \
  --checkpoint-every 1000 --time-limit $(( budget - 15 )) --quiet "$@" > "$out/$name.log" 2>&1
rc=$?
dir=$(ls -d runs/gpu/"$name"-2* 2>/dev/null | tail -1)  # its dated folder
[ -n "$dir" ] && rm -rf "runs/gpu/$name" && mv "$dir" "runs/gpu/$name"
mkdir -p "runs/gpu/$name" && mv "$out/$name.log" "runs/gpu/$name/"
# xz on every core; split into 14 MB parts when larger (the device returns files of at most
# 16 MB): cat NAME.tar.xz.part-* | tar xJf -
tar cf - --exclude=checkpoints --exclude=metrics.jsonl --exclude=tensorboard -C runs/gpu "$name" \
  | xz -T0 -2 > "$out/$name.tar.xz"
if (( $(stat -c %s "$out/$name.tar.xz") > 14000000 )); then
  split -b 14000000 "$out/$name.tar.xz" "$out/$name.tar.xz.part-" && rm "$out/$name.tar.xz"
fi
echo "$name rc=$rc $(( $(date +%s) - t0 )) s card: $(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null)" | tee -a "$out/queue.log"
