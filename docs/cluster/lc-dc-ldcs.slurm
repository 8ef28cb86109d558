#!/bin/bash
# lc-dc-ldcs in 8 shards on SLURM (docs/cluster.md). Submit the array, then the merge:
#   jid=$(sbatch --parsable docs/cluster/lc-dc-ldcs.slurm)
#   sbatch --dependency=afterok:$jid --wrap \
#       'target/release/reproductions merge lc-dc-ldcs --out results/lc-dc-ldcs shards/lc-dc-ldcs-*'
#SBATCH --job-name=lc-dc-ldcs
#SBATCH --array=1-8
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=00:30:00
#SBATCH --output=shards/%x-%a.log
set -euo pipefail
N=8
export RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK
BIN=${BIN:-target/release/reproductions}
"$BIN" lc-dc-ldcs --no-progress --friction 0.04 \
    --shard "$SLURM_ARRAY_TASK_ID/$N" --out "shards/lc-dc-ldcs-$SLURM_ARRAY_TASK_ID"
