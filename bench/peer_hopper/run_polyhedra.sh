#!/usr/bin/env bash
# The peers' polyhedra hopper (../../../shared/peers/yade/hopper_polyhedra.py) and tridem on the
# same 1000 polyhedra: generates the setup, runs Yade's Polyhedra (CGAL) for the peers' 7000 steps
# on one thread (it writes the polyhedra it made, polyhedra_init.txt), turns them into a tridem
# scenario (polyhedra.py) and runs it on 1 and 2 threads. Prints the loop times and appends them
# to bench/results/peer_polyhedra.csv. Needs Debian's yade (apt-get install yade) and
# python3-scipy.
#   bash bench/peer_hopper/run_polyhedra.sh [TRIDEM_BINARY] [PEERS_DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
tridem="$(realpath "${1:-$root/build/tridem}")"
peers="$(realpath "${2:-$root/../shared/peers}")"
command -v yade > /dev/null || { echo "run_polyhedra: yade not found (apt-get install yade)" >&2; exit 1; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
python3 "$peers/gen_setup.py" "$work" > /dev/null
cp "$here/peer_hopper.toml" "$work/"
yade_line=$(cd "$work" && yade -n -x -j1 "$peers/yade/hopper_polyhedra.py" "$work" 2>/dev/null | grep '^RESULT')
echo "yade: $yade_line"
yade_loop=$(sed -E 's/.*loop_s=([0-9.]+).*/\1/' <<< "$yade_line")
yade_steps=$(sed -E 's/.*steps=([0-9]+).*/\1/' <<< "$yade_line")
/usr/bin/python3 "$here/polyhedra.py" "$work" "$work/peer_hopper.toml"
csv="$root/bench/results/peer_polyhedra.csv"
[ -f "$csv" ] || echo "date,code,threads,steps,loop_s,particle_steps_per_s,patches_or_contacts_end,machine" > "$csv"
machine="$(nproc) vCPU $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
yade_contacts=$(sed -E 's/.*contacts_end=([0-9]+).*/\1/' <<< "$yade_line")
echo "$(date -u +%F),yade-polyhedra,1,$yade_steps,$yade_loop,$(python3 -c "print(1000*$yade_steps/$yade_loop)"),$yade_contacts,$machine" >> "$csv"
for threads in 1 2; do
  (cd "$work" && "$tridem" run peer_polyhedra.toml --out "out$threads" --threads "$threads" --quiet)
  read -r steps wall rate < <(python3 -c "import json; j = json.load(open('$work/out$threads/summary.json')); print(j['steps'], j['wall_time'], j['particle_steps_per_second'])")
  patches=$(python3 -c "import json; j = json.load(open('$work/out$threads/summary.json')); print(j.get('final_patches', ''))")
  printf 'tridem threads=%s steps=%s wall=%.1f s particle-steps/s=%.3g\n' "$threads" "$steps" "$wall" "$rate"
  echo "$(date -u +%F),tridem,$threads,$steps,$wall,$rate,$patches,$machine" >> "$csv"
done
