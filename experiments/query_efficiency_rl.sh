#!/usr/bin/env bash
# RL budget curves where queries matter (experiments/results/query-efficiency/README.md):
# one sweep per budget (a vmapped batch spends the reward-model work of its largest budget on
# every run) and one of ppo-true, all with the same --max-queries, under rl-ENV-sFIRST/parts/.
#   bash experiments/query_efficiency_rl.sh ENV SEEDS FIRST_SEED "BUDGETS" [extra sweep options]
# MAX_QUERIES=N: the parts' --max-queries (default: the largest budget; keep it when adding
# budgets later, so that every part ran one config but its budget); SKIP_PPO_TRUE=1: no
# ppo-true part (its curve does not depend on the reward model's settings); TAG=NAME: write to
# rl-ENV-NAME-sFIRST (a setting other than the defaults, given in the extra options).
set -euo pipefail
env=$1; seeds=$2; first=$3; budgets=$4; shift 4
out=experiments/results/query-efficiency/rl-$env${TAG:+-$TAG}-s$first
parts=$out/parts
mkdir -p "$parts"
max=0; for q in $budgets; do (( q > max )) && max=$q; done; max=${MAX_QUERIES:-$max}  # parts merge only with one max
for q in $budgets; do
  [ -n "$(ls -d "$parts"/q$q-* 2>/dev/null)" ] || \
    .venv/bin/predilect sweep --env "$env" --methods baseline,predilect --queries "$q" \
      --seeds "$seeds" --seed "$first" --max-queries "$max" --out "$parts" --name "q$q" --quiet "$@"
done
[ -n "${SKIP_PPO_TRUE:-}" ] || [ -n "$(ls -d "$parts"/ppo-true-* 2>/dev/null)" ] || \
  .venv/bin/predilect sweep --env "$env" --methods ppo-true --seeds "$seeds" --seed "$first" \
    --max-queries "$max" --out "$parts" --name ppo-true --quiet "$@"
# experiments/query_efficiency.py reads the parts as one curve; `predilect merge OUT PARTS...`
# joins them into one sweep folder (they differ only in their default budget)
echo "parts of $env seeds $first.. in $parts; tables: .venv/bin/python experiments/query_efficiency.py"
