#!/usr/bin/env bash
# Selection, then confirmation, of the highlight setting on one GPU, as a chain of device
# commands on one warm machine: each call does the next part within BUDGET_S seconds.
#
#   bash benchmarks/select_confirm_gpu.sh BUDGET_S     # every call the same
#
# 1. The selection grids of experiments/selection.py (HalfCheetah with --ls-iterations 4 and
#    Reacher, side by side, seeds 0-4), started or resumed; each env's folder is marked done
#    when its grid finished (runs/sel/ENV.done).
# 2. Once both are done: experiments/select_setting.py applies the rule of
#    experiments/results/selection/README.md ($OUT/selection.md, runs/sel/chosen.env).
# 3. With time left (over 150 s): the confirmation grids with the chosen setting on fresh
#    seeds 10-19: baseline, predilect and llm-only at 100/200/400 queries plus ppo-true, paper
#    preset, HalfCheetah with --ls-iterations 4 (runs/gpu/ENV-confirm-*, marked ENV.done).
# Everything but the checkpoints comes back under $OUT (sel.tgz, confirm.tgz, logs).
# DEFAULTS=1 confirms the shipped defaults (TrainConfig's highlight form and explainer mode, every
# feature) first and runs the selection grids after it with the time left, as a check of the
# choice rather than its source.
# ENVS=halfcheetah (or reacher) runs that env's grids alone, which is faster than two processes
# time-sharing the card; a later call with the other env (or both) goes on from there.
# PRESET=smoke STEPS=2048 checks the chain on a CPU in minutes.
set -u
budget=${1:-570}
t0=$(date +%s)
out=${OUT:-runs/out}
mkdir -p "$out" runs/sel runs/gpu
export PYTHONUNBUFFERED=1 XLA_PYTHON_CLIENT_PREALLOCATE=false
export JAX_COMPILATION_CACHE_DIR=${JAX_COMPILATION_CACHE_DIR:-$PWD/.cache/jax}
left() { echo $(( budget - ($(date +%s) - t0) - 25 )); }
home() { [ "$1" = sel ] && echo runs/sel || echo runs/gpu; }  # where KIND's folders go

# run_part KIND ENV LIMIT: start or resume one env's grid of KIND (sel | confirm) in the
# background; its pid goes to $pid.
run_part() {
  local kind=$1 env=$2 limit=$3 dir args
  if [ "$kind" = sel ]; then
    dir=$(ls -d runs/sel/"$env"-selection-* 2>/dev/null | tail -1)
    if [ -n "$dir" ]; then args=(--resume "$dir")
    else
      args=(--env "$env" --seeds 5 --seed 0 --out runs/sel --preset "${PRESET:-paper}"
            ${STEPS:+--steps "$STEPS"})
      [ "$env" = halfcheetah ] && args+=(--ls-iterations 4)
    fi
    cmd=(python3 experiments/selection.py)
  else
    dir=$(ls -d runs/gpu/"$env"-confirm-* 2>/dev/null | tail -1)
    if [ -n "$dir" ]; then args=(--resume "$dir")
    else
      # shellcheck disable=SC1091
      . runs/sel/chosen.env
      args=(--env "$env" --preset "${PRESET:-paper}" ${STEPS:+--steps "$STEPS"} --methods baseline,predilect,llm-only,ppo-true
            --queries 100,200,400 --max-queries 400 --seeds 10 --seed 10 --checkpoint-every 4
            --out runs/gpu --name "$env-confirm" --highlight-form "$FORM" --explainer "$EXPLAINER"
            --explain-features "$FEATURES")
      [ "${PRESET:-paper}" = paper ] && args+=(--chunk 25)
      [ "$env" = halfcheetah ] && args+=(--ls-iterations 4)
    fi
    cmd=(python3 -m predilect_jax.cli sweep)
  fi
  ( timeout -k 5 $(( limit + 15 )) "${cmd[@]}" "${args[@]}" --time-limit "$limit" \
      >> "$out/$kind-$env.log" 2>&1
    rc=$?; echo "$kind $env exit $rc" >> "$out/exits"
    [ $rc = 0 ] && touch "$(home "$kind")/$env.done" ) &
  pid=$!
}

# run_stage KIND: every env of KIND not done yet, side by side, within the time left.
run_stage() {
  local kind=$1 pids=() env
  for env in ${ENVS:-halfcheetah reacher}; do
    [ -e "$(home "$kind")/$env.done" ] && continue
    run_part "$kind" "$env" "$(left)"
    pids+=("$pid")
  done
  for p in "${pids[@]}"; do wait "$p"; done
}

run_select() {
  run_stage sel
  if [ -e runs/sel/halfcheetah.done ] && [ -e runs/sel/reacher.done ]; then
    sel=$(ls -d runs/sel/*-selection-* | sort)
    if [ ! -e runs/sel/selection.md ]; then
      # shellcheck disable=SC2086
      python3 experiments/select_setting.py $sel > runs/sel/selection.md 2>&1
    fi
    if [ ! -e runs/sel/chosen.env ]; then
      # shellcheck disable=SC2086
      python3 experiments/select_setting.py --shell $sel > runs/sel/chosen.env
    fi
    cp runs/sel/selection.md "$out/" 2>/dev/null
    cat runs/sel/selection.md
  fi
}
run_confirm() {
  if [ -s runs/sel/chosen.env ] && [ "$(left)" -gt 150 ]; then
    run_stage confirm
  fi
}
if [ -n "${DEFAULTS:-}" ]; then
  [ -e runs/sel/chosen.env ] || python3 -c "
from predilect_jax.core.train import TrainConfig
c = TrainConfig()
print(f'FORM={c.highlight_form} EXPLAINER={c.explainer_mode} FEATURES=all')" > runs/sel/chosen.env
  cat runs/sel/chosen.env
  run_confirm
  if [ -e runs/gpu/halfcheetah.done ] && [ -e runs/gpu/reacher.done ] && [ "$(left)" -gt 150 ]; then
    run_select
  fi
else
  run_select
  run_confirm
fi
tar czf "$out/sel.tgz" --exclude=checkpoints runs/sel
tar czf "$out/confirm.tgz" --exclude=checkpoints runs/gpu
tail -n 4 "$out"/*.log
ls runs/sel/*.done runs/gpu/*.done 2>/dev/null
