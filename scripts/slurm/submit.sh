#!/usr/bin/env bash
# Submits a drillvision campaign to Slurm: a job array of N shards, then the merge as a job that
# starts only when every shard succeeded (--dependency=afterok). Prints the two job ids.
#   scripts/slurm/submit.sh budget   BUDGET TRIALS N DIR [SEED]   -> DIR/results.json, DIR/report/
#   scripts/slurm/submit.sh detector BUDGET FRAMES N DIR [SEED]   -> DIR/results.json
# Extra sbatch options (partition, account, time) go in SBATCH_* environment variables, which
# sbatch reads itself (e.g. SBATCH_PARTITION=short). DRILLVISION names the binary.
set -euo pipefail
if [ $# -lt 5 ]; then
    sed -n '2,8p' "$0" >&2
    exit 2
fi
kind=$1 budget=$2 size=$3 n=$4 dir=$5 seed=${6:-1}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$dir"
case "$kind" in
budget)
    shard_args=(--trials "$size" --seed "$seed")
    merge_args=(--format json --report "$dir/report")
    ;;
detector)
    shard_args=(--detector-study "$size" --seed "$seed")
    merge_args=(--detector-study "$size" --seed "$seed" --format json)
    ;;
*)
    echo "submit.sh: the kind is budget or detector, not '$kind'" >&2
    exit 2
    ;;
esac
array=$(sbatch --parsable --array=1-"$n" --output="$dir/shard-%a.log" \
    "$here/campaign.sbatch" shard "$budget" "$dir" "${shard_args[@]}")
array=${array%%;*}
merge=$(sbatch --parsable --dependency=afterok:"$array" --output="$dir/results.json" \
    --error="$dir/merge.log" "$here/campaign.sbatch" merge "$budget" "$dir" "${merge_args[@]}")
echo "$array ${merge%%;*}"
