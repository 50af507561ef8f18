#!/usr/bin/env bash
# Builds a map on a Slurm cluster: a job array of N `skyfix db build --shard K/N` tasks, then a
# merge job that runs once all of them have succeeded. Prints the two job ids.
#
#   scripts/slurm/submit-db-build.sh N PARTS_DIR OUT.db [sbatch options --] db build options...
#   scripts/slurm/submit-db-build.sh 16 /shared/parts /shared/area.db --partition=batch -- --map /shared/area/*.tif
#
# PARTS_DIR and OUT.db must be on a filesystem every node sees. SKYFIX names the skyfix binary
# the jobs run (default: the one on PATH); job logs go to PARTS_DIR/logs/.
set -euo pipefail
if (($# < 4)); then
  sed -n '2,10p' "$0" >&2
  exit 2
fi
n=$1 parts=$2 out=$3
shift 3
sbatch_opts=()
if [[ " $* " == *" -- "* ]]; then
  while [[ $1 != -- ]]; do sbatch_opts+=("$1"); shift; done
  shift
fi
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$parts/logs"
export SKYFIX=${SKYFIX:-$(command -v skyfix || true)}
[[ -n $SKYFIX ]] || { echo "submit-db-build: set SKYFIX to the skyfix binary" >&2; exit 2; }
array=$(sbatch --parsable --export=ALL --array=0-$((n - 1)) --output="$parts/logs/build-%A_%a.out" \
  "${sbatch_opts[@]}" "$here/db-build.sbatch" "$parts" "$n" "$@")
merge=$(sbatch --parsable --export=ALL --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
  --output="$parts/logs/merge-%j.out" "${sbatch_opts[@]}" "$here/db-merge.sbatch" "$parts" "$n" "$out")
echo "build array $array ($n tasks), merge $merge -> $out"
