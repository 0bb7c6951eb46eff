#!/usr/bin/env bash
# Measures the CPU figures docs/benchmarks.md quotes, each through benchmarks/record.py into
# benchmarks/results/NAME-cpu.json (command, machine, commit, stdout and its tables). Run it on
# the 2-core CPU with nothing else running (about 20 minutes):
#
#   bash benchmarks/cpu_raw_outputs.sh [NAME ...]
#
# NAME: env_throughput-social_nav, env_throughput-halfcheetah-ls, vmap_runs-halfcheetah-ls,
# ls_cap_check-halfcheetah, ls_cap_check-walker2d, ls_cap_check-reacher, reward_steps-target
# (default: all).
set -u
py=${PY:-.venv/bin/python}
export JAX_COMPILATION_CACHE_DIR=${JAX_COMPILATION_CACHE_DIR:-$PWD/.cache/jax}
names=${*:-env_throughput-social_nav env_throughput-halfcheetah-ls vmap_runs-halfcheetah-ls ls_cap_check-halfcheetah ls_cap_check-walker2d ls_cap_check-reacher reward_steps-target}
for name in $names; do
  case $name in
    env_throughput-social_nav) cmd=(benchmarks/env_throughput.py --env social_nav --batch 256 --steps 200 --repeat 3) ;;
    env_throughput-halfcheetah-ls) cmd=(benchmarks/env_throughput.py --env halfcheetah --batch 32 --steps 50 --ls-iterations 50,4 --repeat 3) ;;
    vmap_runs-halfcheetah-ls) cmd=(benchmarks/vmap_runs.py --env halfcheetah --preset paper --runs 1 --updates 4 --ls-iterations 0,4) ;;
    ls_cap_check-halfcheetah) cmd=(experiments/ls_cap_check.py --env halfcheetah) ;;
    ls_cap_check-walker2d) cmd=(experiments/ls_cap_check.py --env walker2d) ;;
    ls_cap_check-reacher) cmd=(experiments/ls_cap_check.py --env reacher --caps 4,8) ;;
    reward_steps-target) cmd=(benchmarks/reward_steps.py --env target --budgets 10,100 --runs 4) ;;
    *) echo "unknown $name"; continue ;;
  esac
  start=$(date +%s)
  "$py" benchmarks/record.py "benchmarks/results/$name-cpu.json" -- "$py" "${cmd[@]}" > /dev/null
  echo "$name rc=$? $(( $(date +%s) - start )) s"
done
