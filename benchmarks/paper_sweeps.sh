#!/usr/bin/env bash
# The paper sweeps on one GPU, chained over 10-minute device commands.
#
#   bash benchmarks/paper_sweeps.sh start  BUDGET_S [METHODS [SEEDS]]  # first command
#   bash benchmarks/paper_sweeps.sh resume BUDGET_S                    # next ones, same machine
#
# Runs the HalfCheetah and Reacher sweeps of the paper comparison (paper preset, 1M steps;
# default grid: 4 methods x budgets 100/200/400 x 10 seeds = 100 runs per env) side by side as
# two processes on the one GPU, each stopping cleanly with a checkpoint before BUDGET_S seconds
# have passed (exit status 3 when unfinished). Checkpoints stay on the machine under runs/gpu; the metrics, summaries and
# logs come back under $OUT (the checkpoints are left out: about 7 MB per run).
# ENVS="halfcheetah" (or "reacher") runs one env alone, which is faster than two processes
# time-sharing the card; CKPT_EVERY sets --checkpoint-every (a stop at the time limit always
# writes one); FIRST_SEED=5 with SEEDS=5 runs seeds 5-9 (one part of a grid split over sessions;
# `predilect merge` joins the parts' folders); LS_ITERATIONS=4 passes --ls-iterations 4 (the MJX
# solver's line-search cap; 2.5x the grid's speed on HalfCheetah, docs/benchmarks.md);
# NAME=confirm names the folders ENV-confirm-*; EXTRA="--explainer comparative ..." adds
# options to both envs' sweeps.
set -u
mode=${1:?start or resume}
budget=${2:-540}
methods=${3:-baseline,predilect,llm-only,ppo-true}
seeds=${4:-10}
t0=$(date +%s)
out=${OUT:-runs/out}
mkdir -p "$out" runs/gpu
export PYTHONUNBUFFERED=1 XLA_PYTHON_CLIENT_PREALLOCATE=false
export JAX_COMPILATION_CACHE_DIR=${JAX_COMPILATION_CACHE_DIR:-$PWD/.cache/jax}
limit=$(( budget - ($(date +%s) - t0) - 25 ))
pids=()
for env in ${ENVS:-halfcheetah reacher}; do
  if [ "$mode" = start ]; then
    args=(--env "$env" --preset paper --methods "$methods"
          --queries 100,200,400 --seeds "$seeds" --seed "${FIRST_SEED:-0}" --chunk 25
          --checkpoint-every "${CKPT_EVERY:-4}" --out runs/gpu --name "$env-${NAME:-paper}"
          ${LS_ITERATIONS:+--ls-iterations "$LS_ITERATIONS"} ${EXTRA:-})
  else
    args=(--resume "$(ls -d runs/gpu/"$env"-"${NAME:-paper}"-* | tail -1)")
  fi
  timeout -k 5 $(( limit + 15 )) python3 -m predilect_jax.cli sweep "${args[@]}" \
      --time-limit "$limit" >> "$out/$env.log" 2>&1 &
  pids+=($!)
done
for p in "${pids[@]}"; do wait "$p"; echo "exit $?" >> "$out/exits"; done
tar czf "$out/runs.tgz" --exclude=checkpoints runs/gpu
tail -n 3 "$out"/*.log
