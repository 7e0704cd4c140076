#!/usr/bin/env bash
# The whole-step matrix of issue 6 on the SPEC §6 hopper: 1000 spheres and 1000 granulates of
# 10, 20, 40 and 60 triangles on 1 and 2 threads, timed from the state at 0.2 s (the first layers
# in the funnel and through the outlet); the 30x30x12 hopper (10 800 granulates of 20 triangles)
# from 0.1 s, when its lowest layer reaches the funnel, and from 0.3 s, when the funnel is full
# and discharging (8944 left: the lattice is wider than the funnel's top); and the 41x41x60 one
# (100 860 granulates) from its fourth step, for time per step and peak memory. Writes
# bench/results/hopper.csv, and cores_probe's figures before and after it in hopper_cores.txt.
#
#   bash bench/hopper_matrix.sh [build dir (default build)] [csv (default bench/results/hopper.csv)]
#
# With STATES=DIR the saved states are kept in DIR and read back by the next run (the 10.8k
# hopper's state at 0.3 s takes ~9 minutes to simulate). ONLY=10.8k,100k runs only those
# rows and appends them to the CSV. ROUNDS=R times every row's thread counts R times in turn
# and keeps each one's fastest (hopper_bench --rounds; default 1).
#
# Every row's time is the same steps from the same saved state on each thread count (the state
# hashes of a case agree). Run it on an otherwise idle machine: the figures are wall times.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
csv="${2:-$here/bench/results/hopper.csv}"
bench="$build/bench/hopper_bench"
rounds="--rounds ${ROUNDS:-1}"
[ -x "$bench" ] || { echo "hopper_matrix: $bench not built (cmake --build $build --target hopper_bench)" >&2; exit 1; }
[ -n "${ONLY:-}" ] || rm -f "$csv"
mkdir -p "$(dirname "$csv")"
spheres="$here/scenarios/hopper_spheres.toml"
granulates="$here/scenarios/hopper_granulates.toml"
# Where the host put the two vCPUs decides what a second thread gives (docs/performance.md):
# cores_probe's figures before and after the matrix go beside the CSV.
probe="$build/bench/cores_probe"
cores="${csv%.csv}_cores.txt"
[ -x "$probe" ] && { date -u +%FT%TZ; "$probe"; } > "$cores"
state() { if [ -n "${STATES:-}" ]; then mkdir -p "$STATES" && echo "--state $STATES/$1.bin"; fi; }
want() { [ -z "${ONLY:-}" ] || [[ ",$ONLY," == *",$1,"* ]]; }
if want 1k; then
  "$bench" $rounds --csv "$csv" --from 0.2 --steps 2000 --label "1k spheres" $(state spheres_1k) "$spheres"
  for t in 10 20 40 60; do
    "$bench" $rounds --csv "$csv" --from 0.2 --steps 300 --label "1k granulates $t" $(state g${t}_1k) \
      --set lattice.triangles=$t "$granulates"
  done
fi
if want 10.8k; then
  "$bench" $rounds --csv "$csv" --from 0.1 --steps 200 --label "10.8k granulates 20" $(state g20_10k8_01) \
    --set lattice.triangles=20 --set 'lattice.count=[30,30,12]' "$granulates"
  "$bench" $rounds --csv "$csv" --from 0.3 --steps 100 --label "10.8k granulates 20 full" \
    $(state g20_10k8_03) --set lattice.triangles=20 --set 'lattice.count=[30,30,12]' "$granulates"
fi
if want 100k; then
  # 3 untimed steps first: the first step sizes the step's buffers, whose page faults for
  # 100 000 bodies would dominate 20 timed steps.
  "$bench" $rounds --csv "$csv" --from 0 --warmup 3 --steps 20 --label "100k granulates 20" \
    --set lattice.triangles=20 --set 'lattice.count=[41,41,60]' "$granulates"
fi
[ -x "$probe" ] && "$probe" >> "$cores" && cat "$cores"
echo "wrote $csv"
