#!/usr/bin/env bash
# Re-measures the GPU figures docs/benchmarks.md quotes without a committed raw output, each
# through benchmarks/record.py into $OUT/raw/NAME.json (command, machine, commit, stdout and its
# tables), within BUDGET_S seconds:
#
#   bash benchmarks/gpu_raw_outputs.sh BUDGET_S
#
# Copy the JSON files to benchmarks/results/ and cite them where the figures are quoted. On a
# CPU, SMALL=1 PY=.venv/bin/python runs every piece at a toy size to check the script.
set -u
budget=${1:-560}
t0=$(date +%s)
out=${OUT:-runs/out}/raw
mkdir -p "$out"
export PYTHONUNBUFFERED=1 XLA_PYTHON_CLIENT_PREALLOCATE=false
export JAX_COMPILATION_CACHE_DIR=${JAX_COMPILATION_CACHE_DIR:-$PWD/.cache/jax}
py=${PY:-python3}
small=${SMALL:-}
left() { echo $(( budget - ($(date +%s) - t0) - 15 )); }
piece() {  # piece NAME SECONDS_NEEDED ARGS...: record one benchmark if there is time for it
  local name=$1 need=$2; shift 2
  if (( $(left) < need )); then echo "skip $name: $(left) s left, needs about $need"; return; fi
  timeout -k 5 $(( $(left) + 5 )) "$py" benchmarks/record.py "$out/$name.json" -- "$py" "$@" \
    > "$out/$name.log" 2>&1
  echo "$name rc=$? $(( $(date +%s) - t0 )) s"
}
if [ -n "$small" ]; then
  piece env_throughput-social_nav-gpu 10 benchmarks/env_throughput.py --env social_nav --batch 64 --steps 10
  piece vmap_runs-halfcheetah-1-32-gpu 10 benchmarks/vmap_runs.py --env target --preset smoke --runs 1,2 --updates 2
else
  piece env_throughput-social_nav-gpu 60 benchmarks/env_throughput.py --env social_nav --batch 256,4096,16384 --steps 200
  piece vmap_runs-halfcheetah-1-32-gpu 120 benchmarks/vmap_runs.py --env halfcheetah --preset paper --runs 1,32 --updates 20
  piece vmap_runs-halfcheetah-100-ls-gpu 200 benchmarks/vmap_runs.py --env halfcheetah --preset paper --runs 100 --updates 10 --ls-iterations 0,4
  piece env_throughput-halfcheetah-ls-gpu 60 benchmarks/env_throughput.py --env halfcheetah --batch 3200 --steps 100 --ls-iterations 50,4
  piece ppo_throughput-halfcheetah-gpu 150 benchmarks/ppo_throughput.py --num-envs 2048 --unroll 20 --minibatches 32 --epochs 4 --updates 10
fi
echo "card: $(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null)"
ls "$out"
