#!/usr/bin/env bash
# Joins the N parts of a map built by db-build.sbatch and trains its global index: the job
# submit-db-build.sh runs after every array task has succeeded (--dependency=afterok).
#
#   sbatch --dependency=afterok:ARRAY_JOB scripts/slurm/db-merge.sbatch PARTS_DIR 8 /shared/area.db
#SBATCH --job-name=skyfix-db-merge
#SBATCH --cpus-per-task=2
set -euo pipefail
parts=$1 n=$2 out=$3
files=()
for ((k = 0; k < n; k++)); do files+=("$parts/part-$k-of-$n.db"); done
exec "${SKYFIX:-skyfix}" db merge -q --force "${files[@]}" --out "$out"
