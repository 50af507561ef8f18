#!/usr/bin/env bash
# One part of a map, as one task of a Slurm job array: task K of N builds part K/N with
# `skyfix db build --shard K/N`. Submitted by submit-db-build.sh (which also chains the merge);
# by hand:
#
#   sbatch --array=0-7 scripts/slurm/db-build.sbatch PARTS_DIR 8 --map /shared/area/*.tif
#
# Arguments: the folder of the parts (on a filesystem every node sees), N, then the options of
# `skyfix db build` other than --out and --shard. SKYFIX (default: skyfix on PATH) names the
# binary. A task that is requeued or run again resumes its part where it stopped.
#SBATCH --job-name=skyfix-db-build
#SBATCH --cpus-per-task=2
set -euo pipefail
parts=$1 n=$2
shift 2
k=${SLURM_ARRAY_TASK_ID:?run as a job array task (sbatch --array=0-N-1)}
mkdir -p "$parts"
exec "${SKYFIX:-skyfix}" db build -q --threads "${SLURM_CPUS_PER_TASK:-0}" --shard "$k/$n" \
  --out "$parts/part-$k-of-$n.db" "$@"
