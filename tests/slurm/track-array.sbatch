#!/bin/bash
# Tracks a manifest of takes as a Slurm job array: one array task per GPU, each running every N-th
# take (vk-posetrack batch reads its task id). Submit with as many tasks as shards:
#
#   sbatch --array=0-3 tests/slurm/track-array.sbatch takes.toml runs --shards 4 [batch flags]
#
# A task that failed (a node lost, a time limit) is submitted again on its own with the same
# --shards; it skips the takes it finished and resumes the one it was on:
#
#   sbatch --array=2 tests/slurm/track-array.sbatch takes.toml runs --shards 4
#
# VK_POSETRACK names the binary (default: vk-posetrack on PATH). The output folder must be on a
# file system every node sees.
#SBATCH --job-name=vk-posetrack
#SBATCH --gres=gpu:1
#SBATCH --cpus-per-task=4
#SBATCH --output=vk-posetrack-%A_%a.out
set -euo pipefail
manifest=${1:?usage: sbatch --array=0-(N-1) track-array.sbatch MANIFEST OUTDIR --shards N [batch flags]}
out=${2:?output folder}
shift 2
# With ConstrainDevices=yes in the cluster's cgroup.conf the task sees only the GPU Slurm gave it,
# and Vulkan's default device is that one; without it, give the device (--device) per task.
exec "${VK_POSETRACK:-vk-posetrack}" batch "$manifest" --out "$out" "$@"
