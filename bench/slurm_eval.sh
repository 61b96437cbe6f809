#!/bin/bash
#SBATCH --job-name=amslam-eval
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --output=runs/slurm-%A_%a.log
# One shard of alfred_dev_unseen per array task; merge when all are done:
#   sbatch --dependency=afterok:<array job id> --wrap \
#     '.venv/bin/python orchestrate.py merge runs/ore-shard-* --out runs/ore'
# Array tasks that share a host need their own domains: --domain-id $((10 + 2 * SLURM_ARRAY_TASK_ID)).
cd "$SLURM_SUBMIT_DIR"
.venv/bin/python orchestrate.py eval --split alfred_dev_unseen --episodes 778 \
    --variant oracle-random-explore --workers 2 \
    --shard "$SLURM_ARRAY_TASK_ID/8" --out "runs/ore-shard-$SLURM_ARRAY_TASK_ID" --resume \
    --domain-id $((10 + 2 * SLURM_ARRAY_TASK_ID))
