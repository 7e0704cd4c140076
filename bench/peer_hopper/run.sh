#!/usr/bin/env bash
# The peers' hopper benchmark run by tridem on the same work (../../../shared/peers/README.md):
# generates the setup, runs peer_hopper.toml for 100 000 steps on 1 and 2 threads, prints the
# wall time, particle-steps per second and the discharged count after 1 s, and appends them to
# bench/results/peer_hopper.csv. Time a peer (e.g. `lmp -in .../lammps/in.hopper`) in the same
# session: figures on a shared machine move by 10-20 %.
#   bash bench/peer_hopper/run.sh [TRIDEM_BINARY] [PEERS_DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
tridem="$(realpath "${1:-$root/build/tridem}")"
peers="$(realpath "${2:-$root/../shared/peers}")"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
python3 "$peers/gen_setup.py" "$work" > /dev/null
cp "$here/peer_hopper.toml" "$work/"
csv="$root/bench/results/peer_hopper.csv"
[ -f "$csv" ] || echo "date,threads,steps,wall_s,particle_steps_per_s,discharged_1s,machine" > "$csv"
for threads in 1 2; do
  (cd "$work" && "$tridem" run peer_hopper.toml --out "out$threads" --threads "$threads" --quiet)
  read -r steps wall rate < <(python3 -c "import json; j = json.load(open('$work/out$threads/summary.json')); print(j['steps'], j['wall_time'], j['particle_steps_per_second'])")
  discharged=$(/usr/bin/python3 "$here/discharged.py" "$work/out$threads" | tail -1 | cut -f2)
  printf 'tridem threads=%s steps=%s wall=%.1f s particle-steps/s=%.3g discharged(1 s)=%s\n' \
    "$threads" "$steps" "$wall" "$rate" "$discharged"
  echo "$(date -u +%F),$threads,$steps,$wall,$rate,$discharged,$(nproc) vCPU $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)" >> "$csv"
done
