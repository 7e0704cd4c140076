#!/usr/bin/env bash
# The peers' hopper benchmark run by tridem on the same work (../../../shared/peers/README.md):
# generates the setup, runs peer_hopper.toml for 100 000 steps on 1 and 2 threads, prints the
# wall time, particle-steps per second and the discharged count after 1 s, and appends them to
# bench/results/peer_hopper.csv. Right after tridem's one-thread run, every peer of PEERS that is
# installed (default "lammps liggghts": `apt-get install lammps liggghts`; none with PEERS="")
# runs the same setup on one process: its own loop time, particle-steps per second, discharged
# count and tridem's time over it are printed and appended to bench/results/peer_hopper_peers.csv
# (figures on a shared machine move by 10-50 % within minutes: only runs of the same minutes
# compare). LAMMPS's input models the funnel as analytic regions; LIGGGHTS's reads the same STL.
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
machine="$(nproc) vCPU $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
peers_csv="$root/bench/results/peer_hopper_peers.csv"
# One peer on one process in the setup folder: its loop time against tridem's one-thread wall
# (the same 1000 spheres and step count), printed and appended to peers_csv.
run_peer() {
  local code=$1 binary=$2 steps=$3 tridem_wall=$4 log loop discharged
  log="$work/$code.log"
  (cd "$work" && "$binary" -in "$peers/$code/in.hopper" -log none > "$log" 2>&1) ||
    { echo "$code: failed, see its output:" >&2; tail -5 "$log" >&2; return 0; }
  loop=$(sed -n 's/^Loop time of \([0-9.eE+-]*\) on 1 procs.*/\1/p' "$log" | tail -1)
  discharged=$(sed -n 's/.*RESULT .*discharged=\([0-9]*\).*/\1/p' "$log" | tail -1)
  [ -n "$loop" ] || { echo "$code: no loop time in its output" >&2; return 0; }
  [ -f "$peers_csv" ] || echo "date,code,processes,steps,loop_s,particle_steps_per_s,discharged_1s,tridem_1thread_wall_s,machine" > "$peers_csv"
  python3 - "$code" "$steps" "$loop" "$discharged" "$tridem_wall" "$machine" "$peers_csv" <<'PY'
import datetime, sys
code, steps, loop, out, tridem, machine, csv = sys.argv[1:8]
steps, loop, tridem = int(steps), float(loop), float(tridem)
rate = 1000 * steps / loop
print(f"{code} processes=1 steps={steps} loop={loop:.1f} s particle-steps/s={rate:.3g} "
      f"discharged(1 s)={out}; tridem's one-thread time over it: {tridem / loop:.2f}x")
date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
with open(csv, "a") as f:
    f.write(f"{date},{code},1,{steps},{loop},{rate},{out},{tridem},{machine}\n")
PY
}
for threads in 1 2; do
  (cd "$work" && "$tridem" run peer_hopper.toml --out "out$threads" --threads "$threads" --quiet)
  read -r steps wall rate < <(python3 -c "import json; j = json.load(open('$work/out$threads/summary.json')); print(j['steps'], j['wall_time'], j['particle_steps_per_second'])")
  discharged=$(/usr/bin/python3 "$here/discharged.py" "$work/out$threads" | tail -1 | cut -f2)
  printf 'tridem threads=%s steps=%s wall=%.1f s particle-steps/s=%.3g discharged(1 s)=%s\n' \
    "$threads" "$steps" "$wall" "$rate" "$discharged"
  echo "$(date -u +%F),$threads,$steps,$wall,$rate,$discharged,$machine" >> "$csv"
  if [ "$threads" = 1 ]; then
    for code in ${PEERS-lammps liggghts}; do
      case $code in lammps) binary=lmp ;; liggghts) binary=liggghts ;; *) echo "run.sh: unknown peer '$code' (lammps, liggghts)" >&2; continue ;; esac
      if command -v "$binary" > /dev/null; then run_peer "$code" "$binary" "$steps" "$wall"
      else echo "$code: not installed (apt-get install $code), not run" >&2; fi
    done
  fi
done
