#!/usr/bin/env bash
# The selection grids of experiments/selection.py on one GPU, HalfCheetah and Reacher side by
# side, each stopping with a checkpoint before BUDGET_S seconds (exit 3 when unfinished).
#   bash benchmarks/selection_gpu.sh start BUDGET_S    # first command
#   bash benchmarks/selection_gpu.sh resume BUDGET_S   # next ones, same warm machine
# Metrics, summaries and logs come back under $OUT (checkpoints stay under runs/sel).
set -u
mode=${1:?start or resume}
budget=${2:-540}
t0=$(date +%s)
out=${OUT:-runs/out}
mkdir -p "$out" runs/sel
export PYTHONUNBUFFERED=1 XLA_PYTHON_CLIENT_PREALLOCATE=false
export JAX_COMPILATION_CACHE_DIR=${JAX_COMPILATION_CACHE_DIR:-$PWD/.cache/jax}
limit=$(( budget - ($(date +%s) - t0) - 25 ))
pids=()
for env in ${ENVS:-halfcheetah reacher}; do
  if [ "$mode" = start ]; then
    args=(--env "$env" --seeds "${SEEDS:-5}" --seed "${FIRST_SEED:-0}" --out runs/sel)
    [ "$env" = halfcheetah ] && args+=(--ls-iterations 4)
  else
    args=(--resume "$(ls -d runs/sel/"$env"-selection-* | tail -1)")
  fi
  timeout -k 5 $(( limit + 15 )) python3 experiments/selection.py "${args[@]}" \
      --time-limit "$limit" >> "$out/$env.log" 2>&1 &
  pids+=($!)
done
for p in "${pids[@]}"; do wait "$p"; echo "exit $?" >> "$out/exits"; done
tar czf "$out/sel.tgz" --exclude=checkpoints runs/sel
tail -n 4 "$out"/*.log
if python3 experiments/select_setting.py $(ls -d runs/sel/*-selection-* | sort) > "$out/selection.md" 2>&1; then
  cat "$out/selection.md"
  python3 experiments/select_setting.py --shell $(ls -d runs/sel/*-selection-* | sort) > "$out/chosen.env"
fi
