#!/usr/bin/env bash
#SBATCH --job-name=drillvision-campaign
#SBATCH --cpus-per-task=1
# One task of a drillvision campaign (spec/budget-evidence.md, "Campaigns on a cluster").
#   campaign.sbatch shard BUDGET DIR ARGS...  this array task's shard:
#       drillvision budget BUDGET ARGS... --shard --out DIR/s{shard}.shard
#       (the index comes from SLURM_ARRAY_TASK_ID, _MIN and _COUNT)
#   campaign.sbatch merge BUDGET DIR ARGS...  the final step, after every shard:
#       drillvision budget BUDGET ARGS... --merge DIR/s*.shard
# scripts/slurm/submit.sh submits both. DRILLVISION names the binary (default: on the PATH).
set -euo pipefail
step=$1
budget=$2
dir=$3
shift 3
bin=${DRILLVISION:-drillvision}
case "$step" in
shard)
    exec "$bin" budget "$budget" "$@" --threads "${SLURM_CPUS_PER_TASK:-1}" --shard --out "$dir/s{shard}.shard"
    ;;
merge)
    shopt -s nullglob
    files=("$dir"/s*.shard)
    if [ ${#files[@]} -eq 0 ]; then
        echo "campaign.sbatch: no shard files in $dir" >&2
        exit 1
    fi
    exec "$bin" budget "$budget" "$@" --merge "${files[@]}"
    ;;
*)
    echo "campaign.sbatch: the step is shard or merge, not '$step'" >&2
    exit 2
    ;;
esac
