#!/usr/bin/env bash
# Data-parallel scaling of `skyear train`: the same job (model, global batch, steps, seed)
# as 1 process x THREADS threads and as NPROC processes x THREADS/NPROC threads through
# `skyear launch ... train --distributed` (c10d/Gloo on loopback). Prints the training
# samples/s of each (last epoch, from metrics.jsonl: forward, backward, all-reduce, AdamW,
# and the data pipeline) and the ratio. Both use the same total number of threads, so on a
# machine with THREADS cores this compares intra-op threading with data parallelism; it is
# not a speed-up from more hardware.
#
#   bash bench/scaling_distributed.sh [path/to/skyear]
#   env: MODEL=ref BATCH=64 SPE=512 EPOCHS=2 NPROC=2 THREADS=2
set -euo pipefail

SKYEAR=${1:-build/bin/skyear}
MODEL=${MODEL:-ref}
BATCH=${BATCH:-64}
SPE=${SPE:-512}
EPOCHS=${EPOCHS:-2}
NPROC=${NPROC:-2}
THREADS=${THREADS:-2}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$SKYEAR" --log-level warn synth-corpus --seconds 60 --out "$tmp/corpus" > /dev/null
common=(train --config "$ROOT/configs/default.yaml" --manifest "$tmp/corpus/manifest.csv" --scenario desert
        --model "$MODEL" --epochs "$EPOCHS" --seed 0 --set "train.batch_size=$BATCH"
        --set "train.samples_per_epoch=$SPE" --set "train.validation_samples=$BATCH" --set train.warmup_epochs=1
        --set train.workers=1 --set train.norm_samples=32)

last_rate() { sed -n 's/.*"samples_per_s":\([0-9.eE+-]*\).*/\1/p' "$1/metrics.jsonl" | tail -n 1; }

t0=$(date +%s.%N)
"$SKYEAR" --threads "$THREADS" --log-level warn "${common[@]}" --out "$tmp/one" > /dev/null
t1=$(date +%s.%N)
"$SKYEAR" launch --nproc "$NPROC" -- --threads $((THREADS / NPROC > 0 ? THREADS / NPROC : 1)) --log-level warn \
  "${common[@]}" --out "$tmp/dist" --distributed > /dev/null
t2=$(date +%s.%N)

one=$(last_rate "$tmp/one")
dist=$(last_rate "$tmp/dist")
cores=$(nproc)
awk -v one="$one" -v dist="$dist" -v t0="$t0" -v t1="$t1" -v t2="$t2" \
    -v model="$MODEL" -v batch="$BATCH" -v steps="$((EPOCHS * SPE / BATCH))" -v n="$NPROC" -v th="$THREADS" -v cores="$cores" 'BEGIN {
  w1 = t1 - t0; w2 = t2 - t1
  printf "model %s, global batch %d, %d steps, %d cores on this machine\n", model, batch, steps, cores
  printf "1 process  x %d threads: %7.1f samples/s (whole run %.1f s)\n", th, one, w1
  printf "%d processes x %d thread%s: %7.1f samples/s (whole run %.1f s)\n", n, (th / n >= 1 ? th / n : 1), (th / n > 1 ? "s" : " "), dist, w2
  printf "ratio (distributed / single): %.2f\n", dist / one
}'
