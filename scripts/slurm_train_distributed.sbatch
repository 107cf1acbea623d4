#!/usr/bin/env bash
# Slurm example: one MAE trained data-parallel across several nodes with
# `skyear train --distributed` (c10d TCPStore + Gloo). One task per node uses all of that
# node's cores; srun gives each task SLURM_PROCID/SLURM_NTASKS/SLURM_LOCALID, which skyear
# reads as RANK/WORLD_SIZE/LOCAL_RANK; rank 0 (first node) hosts the rendezvous store.
# Submit from the checkout: MANIFEST=/shared/corpus/manifest.csv sbatch scripts/slurm_train_distributed.sbatch
# See docs/distributed.md.
#SBATCH --job-name=skyear-train-dist
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=16
#SBATCH --time=12:00:00
#SBATCH --requeue
#SBATCH --output=skyear-train-dist-%j.out
set -euo pipefail

SKYEAR=${SKYEAR:-build/bin/skyear}
CONFIG=${CONFIG:-configs/default.yaml}
MANIFEST=${MANIFEST:?set MANIFEST to the corpus manifest CSV, on a filesystem every node sees}
SCENARIO=${SCENARIO:-desert}
MODEL=${MODEL:-ref}
RHO=${RHO:-0.1}
# The run folder must be on a shared filesystem: rank 0 writes it, and on --resume every
# rank reads the same checkpoint from it.
OUT=${OUT:-checkpoints/${SCENARIO}_${MODEL}_rho${RHO}_dist}

MASTER_ADDR=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
export MASTER_ADDR
export MASTER_PORT=${MASTER_PORT:-$((20000 + SLURM_JOB_ID % 20000))}
# Gloo binds to the address this node's hostname resolves to; name the cluster network's
# interface instead if that is the wrong one:
# export GLOO_SOCKET_IFNAME=ib0

# train.batch_size is the global batch (a multiple of the number of tasks). --resume makes
# a requeued job continue from the last epoch checkpoint (a fresh run starts afresh).
# --kill-on-bad-exit stops every task as soon as one fails; --dist-timeout bounds how long a
# rank waits for a stuck peer.
srun --kill-on-bad-exit=1 "$SKYEAR" --threads "${SLURM_CPUS_PER_TASK:-1}" train --config "$CONFIG" \
  --manifest "$MANIFEST" --scenario "$SCENARIO" --model "$MODEL" --mask-ratio "$RHO" --out "$OUT" \
  --distributed --dist-timeout 900 --resume
