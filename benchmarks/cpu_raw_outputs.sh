#!/usr/bin/env bash
# Measures the CPU figures docs/benchmarks.md quotes, each through benchmarks/record.py into
# benchmarks/results/NAME-cpu.json (command, machine, commit, stdout and its tables). Run it on
# the 2-core CPU with nothing else running (about 20 minutes for the benchmarks):
#
#   bash benchmarks/cpu_raw_outputs.sh [NAME ...]
#
# NAME: env_throughput-social_nav, env_throughput-halfcheetah-ls, vmap_runs-halfcheetah-ls,
# ls_cap_check-halfcheetah, ls_cap_check-walker2d, ls_cap_check-reacher, reward_steps-target
# (default: these), and the experiments docs/design.md quotes: feature_stats-halfcheetah,
# feature_stats-reacher, feature_stats-walker2d (the explainer thresholds), reward_check-reacher,
# reward_check-reacher-raw, reward_check-halfcheetah, reward_check-halfcheetah-raw (the reward
# model on the initial policy's segments, standardised and raw inputs), reward_check-social_nav-
# mix-100 and -1000 (social navigation's reward model on a greedy/random policy mix, 100 and
# 1,000 labels), vmap_branches-social_nav (the shared branch predicates under vmap, about 11
# minutes); "all" runs every one.
set -u
py=${PY:-.venv/bin/python}
export JAX_COMPILATION_CACHE_DIR=${JAX_COMPILATION_CACHE_DIR:-$PWD/.cache/jax}
bench="env_throughput-social_nav env_throughput-halfcheetah-ls vmap_runs-halfcheetah-ls ls_cap_check-halfcheetah ls_cap_check-walker2d ls_cap_check-reacher reward_steps-target"
expts="feature_stats-halfcheetah feature_stats-reacher feature_stats-walker2d reward_check-reacher reward_check-reacher-raw reward_check-halfcheetah reward_check-halfcheetah-raw reward_check-social_nav-mix-100 reward_check-social_nav-mix-1000 vmap_branches-social_nav"
names=${*:-$bench}
[ "$names" = all ] && names="$bench $expts"
for name in $names; do
  case $name in
    env_throughput-social_nav) cmd=(benchmarks/env_throughput.py --env social_nav --batch 256 --steps 200 --repeat 3) ;;
    env_throughput-halfcheetah-ls) cmd=(benchmarks/env_throughput.py --env halfcheetah --batch 32 --steps 50 --ls-iterations 50,4 --repeat 3) ;;
    vmap_runs-halfcheetah-ls) cmd=(benchmarks/vmap_runs.py --env halfcheetah --preset paper --runs 1 --updates 4 --ls-iterations 0,4) ;;
    ls_cap_check-halfcheetah) cmd=(experiments/ls_cap_check.py --env halfcheetah) ;;
    ls_cap_check-walker2d) cmd=(experiments/ls_cap_check.py --env walker2d) ;;
    ls_cap_check-reacher) cmd=(experiments/ls_cap_check.py --env reacher --caps 4,8) ;;
    reward_steps-target) cmd=(benchmarks/reward_steps.py --env target --budgets 10,100 --runs 4) ;;
    feature_stats-halfcheetah) cmd=(experiments/feature_stats.py --env halfcheetah --steps 40000 --reports 2) ;;
    feature_stats-reacher) cmd=(experiments/feature_stats.py --env reacher --steps 100000 --reports 5) ;;
    feature_stats-walker2d) cmd=(experiments/feature_stats.py --env walker2d --steps 40000 --reports 2) ;;
    reward_check-reacher) cmd=(experiments/reacher_reward_check.py --env reacher --policy init) ;;
    reward_check-reacher-raw) cmd=(experiments/reacher_reward_check.py --env reacher --policy init --raw-obs) ;;
    reward_check-halfcheetah) cmd=(experiments/reacher_reward_check.py --env halfcheetah --policy init) ;;
    reward_check-halfcheetah-raw) cmd=(experiments/reacher_reward_check.py --env halfcheetah --policy init --raw-obs) ;;
    reward_check-social_nav-mix-100) cmd=(experiments/reacher_reward_check.py --env social_nav --policy mix --labels 100) ;;
    reward_check-social_nav-mix-1000) cmd=(experiments/reacher_reward_check.py --env social_nav --policy mix --labels 1000) ;;
    vmap_branches-social_nav) cmd=(benchmarks/vmap_branches.py --env social_nav --runs 2 --updates 5) ;;
    *) echo "unknown $name"; continue ;;
  esac
  start=$(date +%s)
  "$py" benchmarks/record.py "benchmarks/results/$name-cpu.json" -- "$py" "${cmd[@]}" > /dev/null
  echo "$name rc=$? $(( $(date +%s) - start )) s"
done
