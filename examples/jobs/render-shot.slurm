#!/bin/bash
# Render a shot as a Slurm job array: array task K of N renders the frames
# f of the shot with f mod N == K, so the N tasks render every frame once
# between them (docs/scenes.md, "Rendering a shot on many machines").
#
#   sbatch examples/jobs/render-shot.slurm               # from the repository root
#   sbatch --array=0-15 examples/jobs/render-shot.slurm  # 16 tasks instead of 8
#
# N is the size of the array, 0-(N-1) with no step: the command reads it from
# SLURM_ARRAY_TASK_COUNT and K from SLURM_ARRAY_TASK_ID. The frames folder
# must be one every node sees (a shared file system). After a task fails or
# is cancelled, submit the same array again: with --skip-existing each task
# renders only the frames still missing, and no frame is ever left
# half-written under its own name.
#SBATCH --job-name=render-shot
#SBATCH --array=0-7
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=8
#SBATCH --time=01:00:00
#SBATCH --output=render-shot-%A_%a.log

set -eu
mkdir -p frames
exec shadec render examples/scenes/corona.toml \
    --frames 0..239 --fps 24 --spp 16 \
    --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" --skip-existing \
    -o frames/corona_%04d.png
