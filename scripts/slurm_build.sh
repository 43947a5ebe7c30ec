#!/usr/bin/env bash
# A sharded `confmap build` as a Slurm job array, and a merge job that runs when every shard
# succeeded (contract §9):
#
#   scripts/slurm_build.sh [--wait] SCENE N OUT.cspace [BUILD OPTIONS…]
#
# Array task I runs `confmap build SCENE --shard I/N -o OUT.parts/part-I.cspace BUILD OPTIONS…`
# (e.g. `--clearance --backend gpu`); the merge job (`--dependency=afterok:<array>`) writes
# OUT.cspace and removes nothing. Job logs go to OUT.parts/. `--wait` blocks until the merge
# job ends and exits with its status (CI uses it). Extra sbatch options for every job (partition,
# account, time, memory) come from $SBATCH_OPTS, e.g. SBATCH_OPTS="-p gpu --gres=gpu:1 -t 1:00:00".
# The binary is $CONFMAP (default: target/release/confmap, made absolute), and must be
# reachable at the same path on the compute nodes (a shared file system).
set -euo pipefail

wait_flag=()
if [[ "${1:-}" == "--wait" ]]; then
  wait_flag=(--wait)
  shift
fi
if [[ $# -lt 3 ]]; then
  echo "usage: $0 [--wait] SCENE N OUT.cspace [BUILD OPTIONS…]" >&2
  exit 2
fi
scene="$(realpath "$1")"
n="$2"
out="$(realpath -m "$3")"
shift 3
if ! [[ "$n" =~ ^[1-9][0-9]*$ ]]; then
  echo "$0: N = '$n' is not a positive whole number" >&2
  exit 2
fi
confmap="$(realpath "${CONFMAP:-target/release/confmap}")"
[[ -x "$confmap" ]] || { echo "$0: $confmap is not an executable (set CONFMAP)" >&2; exit 2; }
parts="${out%.cspace}.parts"
mkdir -p "$parts"
# shellcheck disable=SC2206
extra_sbatch=(${SBATCH_OPTS:-})
build_args=("$@")

# One array task per shard; %a is the task index in the log name.
array_id="$(sbatch --parsable "${extra_sbatch[@]}" --job-name=confmap-shard \
  --array="0-$((n - 1))" --chdir="$PWD" --output="$parts/shard-%a.log" \
  --wrap="$(printf '%q ' "$confmap" build "$scene" --shard "\$SLURM_ARRAY_TASK_ID/$n" \
    -o "$parts/part-\$SLURM_ARRAY_TASK_ID.cspace" "${build_args[@]}" | sed 's/\\\$/$/g')")"
array_id="${array_id%%;*}"
echo "submitted shard array $array_id (tasks 0-$((n - 1)))" >&2

parts_list=()
for ((i = 0; i < n; i++)); do parts_list+=("$parts/part-$i.cspace"); done
merge_id="$(sbatch --parsable "${extra_sbatch[@]}" "${wait_flag[@]}" --job-name=confmap-merge \
  --dependency="afterok:$array_id" --kill-on-invalid-dep=yes --chdir="$PWD" \
  --output="$parts/merge.log" \
  --wrap="$(printf '%q ' "$confmap" merge "${parts_list[@]}" -o "$out")")"
echo "submitted merge job ${merge_id%%;*} (after $array_id) → $out" >&2
