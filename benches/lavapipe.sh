#!/usr/bin/env bash
# lavapipe against the CPU backend on this machine (BENCHMARKS.md, "The span raster on lavapipe,
# and Mesa 25"): `bench` on the paper's capture (10 views, 720x576) at 10 particles, both backends in
# each run, for every binary under every Mesa, ROUNDS times in turn (the machines are shared: the
# spread between rounds is the noise). The ratio is of pose-view evaluations per second, the CPU
# backend's wall time against lavapipe's at 8 iterations per submission (`--batch 8`).
#   bash benches/lavapipe.sh BINARY [BINARY...]
# ICDS="name=/path/lvp_icd.json ..." names the Mesa builds (default: the system's, as "system");
# a Mesa unpacked from its .deb (`dpkg -x`) is used through its ICD file, with library_path absolute.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: lavapipe.sh BINARY [BINARY...]" >&2; exit 2; }
rounds=${ROUNDS:-3}
cap=${CAP:-/tmp/cap10}
read -r -a icds <<<"${ICDS:-system=}"
[ -d "$cap" ] || "$1" synth --out "$cap" --cameras 10 --width 720 --height 576 --frames 0..4 >/dev/null
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
for round in $(seq "$rounds"); do
  for bin in "$@"; do
    for icd in "${icds[@]}"; do
      name=${icd%%=*} file=${icd#*=}
      out=$(env ${file:+VK_ICD_FILENAMES=$file} "$bin" bench "$cap" --particles 10 --reps 10 --track-frames 0 --batch 8 --batches 8 2>&1)
      echo "$out" | awk -v r="$round" -v b="$("$bin" --version | sed 's/.*(\(.*\))/\1/')" -v m="$name" '
        /^backend vulkan/ { dev = $0; sub(/^backend vulkan \(/, "", dev); sub(/\):.*/, "", dev) }
        /^iteration \(wall\) / { cpu = $(NF-1) }
        /^raster_project / { proj = $(NF-1) / 1000 }
        /^raster / { ras = $(NF-1) / 1000 }
        /^iteration \(device\)/ { devit = $(NF-1) / 1000 }
        /^iteration \(wall, / { wall = $(NF-1) / 1000 }
        /^vulkan \/ cpu/ { ratio = $NF }
        END { printf "round %s  %s  mesa %-8s cpu %6.2f ms  lavapipe %6.2f ms (device %6.2f: raster %6.2f, raster_project %5.2f)  ratio %s  [%s]\n", r, b, m, cpu, wall, devit, ras, proj, ratio, dev }'
    done
  done
done
