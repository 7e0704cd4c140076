#!/usr/bin/env python3
"""`tridem check` and `tridem run` as a user runs them: outputs, determinism, checkpoints, signals.

Usage: test_run_command.py TRIDEM_BINARY WORK_DIR SOURCE_DIR
Prints 'N passed, N failed'; exits non-zero on a failure.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

from harness import Harness

harness = Harness(sys.argv[1], sys.argv[2], timeout=300)
tridem, run, check = harness.tridem, harness.run, harness.check
source = os.path.abspath(sys.argv[3])


def summary(d):
    try:
        with open(os.path.join(d, "summary.json")) as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def read(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


# A few spheres and two granulates dropped on a plate: every contact type, a few seconds at most.
SMALL = """\
[simulation]
end_time = 0.2
contact_range = 0.001
seed = 3
threads = 1
domain = { min = [-0.2, -0.2, -0.1], max = [0.2, 0.2, 0.3] }
%(extra)s
[[material]]
name = "wood"
density = 700.0
stiffness = 1e4
damping = 0.2
friction = 0.5
rolling_friction = 0.05

[[body]]
name = "floor"
shape = "plate"
width = 0.15
depth = 0.15
thickness = 0.01

[[body]]
name = "g1"
shape = "granulate"
radius = 0.006
position = [0.0, 0.0, 0.012]
trace = true

[[body]]
name = "g2"
shape = "granulate"
radius = 0.006
position = [0.02, 0.0, 0.03]
velocity = [0.0, 0.0, -0.3]
trace = true

[[lattice]]
name = "balls"
count = [3, 3, %(nz)d]
center = [0.0, 0.0, 0.045]
radius = 0.005
jitter = 0.0005
trace = true

[output]
dir = "out_default"
vtk_every = 0.02
trace_every = 0.005
checkpoint_every = %(ckpt)s
png = true
"""


def pvd_entries(d):
    """The .pvd's (timestep, part, file) entries; an obstacles file is named only by existence:
    a resumed writer stores the unchanged obstacles once more (it forgot their content)."""
    out = []
    for line in read(os.path.join(d, "snapshot.pvd")).splitlines():
        if "<DataSet" not in line:
            continue
        f = line.split('file="')[1].split('"')[0]
        if not os.path.exists(os.path.join(d, f)):
            return ["missing " + f]
        out.append(line.split('file="')[0] + ("" if 'name="obstacles"' in line else f))
    return out


def write(name, text):
    with open(name, "w") as f:
        f.write(text)
    return name


small = write("small.toml", SMALL % {"extra": "", "nz": 1, "ckpt": "0.1"})
other = write("other.toml", SMALL % {"extra": "", "nz": 2, "ckpt": "0.1"})
atrest = write("atrest.toml", SMALL % {"extra": "stop_when_at_rest = 1e-4", "nz": 1,
                                        "ckpt": "0"})
KEYS = ["steps", "simulated_time", "wall_time", "particle_steps_per_second", "max_penetration",
        "final_kinetic_energy", "dissipated_energy", "status", "removed_bodies",
        "punch_through_total", "state_hash"]
HEADER = "time,body,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz"

# --- check -------------------------------------------------------------------------------------
r = run("check", small)
check("check ok", r.returncode == 0 and "12 bodies" in r.stdout and "11 particles" in r.stdout
      and "dt" in r.stdout and "end time 0.2" in r.stdout, r.stdout + r.stderr)
lines = (SMALL % {"extra": "", "nz": 1, "ckpt": "0.1"}).splitlines()
bad_line = next(i for i, l in enumerate(lines) if l.startswith("radius = 0.006")) + 1
broken = write("broken.toml", "\n".join(
    "radius = -1" if i + 1 == bad_line else l for i, l in enumerate(lines)) + "\n")
r = run("check", broken)
check("check broken: exit 1", r.returncode == 1, r.returncode)
check("check broken: names file:line and key", f"broken.toml:{bad_line}:" in r.stderr
      and "radius" in r.stderr, r.stderr)
r = run("run", broken, "--quiet")
check("run broken: exit 1", r.returncode == 1 and f"broken.toml:{bad_line}:" in r.stderr, r.stderr)
r = run("check", "missing.toml")
check("check missing file: exit 1", r.returncode == 1 and "missing.toml" in r.stderr, r.stderr)

# --- run: outputs --------------------------------------------------------------------------------
r = run("run", small, "--out", "full", "--threads", "1")
s = summary("full")
check("run full: exit 0", r.returncode == 0, r.stderr)
check("run full: summary keys", all(k in s for k in KEYS), sorted(s))
check("run full: status end_time", s.get("status") == "end_time", s.get("status"))
check("run full: simulated to 0.2", abs(s.get("simulated_time", 0) - 0.2) < 1e-4, s)
check("run full: hash is hex", len(s.get("state_hash", "")) == 16
      and all(c in "0123456789abcdef" for c in s.get("state_hash", "")), s.get("state_hash"))
check("run full: plain progress line (not a tty)", "steps/s" in r.stderr and "\r" not in r.stderr,
      r.stderr)
traces = read("full/traces.csv").splitlines()
check("traces header", traces and traces[0] == HEADER, traces[:1])
rows = [l.split(",") for l in traces[1:]]
times = sorted({float(x[0]) for x in rows})
check("traces rows: 11 bodies x 41 times", len(rows) == 11 * 41 and len(times) == 41,
      (len(rows), len(times)))
check("traces rows: 15 fields", all(len(x) == 15 for x in rows))
pvd = read("full/snapshot.pvd")
check("pvd lists 11 snapshots", pvd.count('timestep="') == 11 * 3, pvd.count('timestep="'))
missing = [f for f in os.listdir("full") if f.endswith(".vtp")]
check("vtp files present", len(missing) >= 11 * 2 + 1, len(missing))
check("final.png is a PNG", read("full/final.png", "rb")[:8] == b"\x89PNG\r\n\x1a\n")
check("checkpoint written", os.path.getsize("full/checkpoint.bin") > 100)
full_hash = s.get("state_hash")

r = run("run", small, "--out", "full2", "--threads", "2", "--quiet")
s2 = summary("full2")
check("threads 2: exit 0, quiet", r.returncode == 0 and r.stderr == "", r.stderr)
check("threads 1 and 2: same state_hash", s2.get("state_hash") == full_hash,
      (s2.get("state_hash"), full_hash))
check("threads 1 and 2: same traces", read("full2/traces.csv") == read("full/traces.csv"))

# Default output folder: the scenario's output.dir, relative to the working directory.
r = run("run", small, "--end-time", "0.01", "--quiet")
check("default output dir", r.returncode == 0 and os.path.exists("out_default/summary.json"),
      r.stderr)

# --- checkpoint and resume -----------------------------------------------------------------------
r = run("run", small, "--out", "half", "--end-time", "0.1", "--quiet")
h = summary("half")
check("half: exit 0", r.returncode == 0 and abs(h.get("simulated_time", 0) - 0.1) < 1e-4, r.stderr)
shutil.copy("half/checkpoint.bin", "half_checkpoint.bin")
r = run("run", small, "--resume", "half/checkpoint.bin", "--quiet")
s3 = summary("half")
check("resume: exit 0", r.returncode == 0, r.stderr)
check("resume: same state_hash as the straight run", s3.get("state_hash") == full_hash,
      (s3.get("state_hash"), full_hash))
check("resume: same steps", s3.get("steps") == s.get("steps"), (s3.get("steps"), s.get("steps")))
check("resume: traces identical to the straight run",
      read("half/traces.csv") == read("full/traces.csv"))
check("resume: pvd identical to the straight run",
      pvd_entries("half") == pvd_entries("full") and len(pvd_entries("full")) == 33)

# Resuming into a folder that went further truncates its traces and series to the checkpoint.
shutil.copytree("full", "again")
r = run("run", small, "--resume", "half_checkpoint.bin", "--out", "again", "--threads", "2",
        "--quiet")
check("resume over a longer run: same hash, traces, pvd",
      r.returncode == 0 and summary("again").get("state_hash") == full_hash
      and read("again/traces.csv") == read("full/traces.csv")
      and pvd_entries("again") == pvd_entries("full"), r.stderr)

data = read("half_checkpoint.bin", "rb")
with open("truncated.bin", "wb") as f:
    f.write(data[: len(data) // 2])
r = run("run", small, "--resume", "truncated.bin", "--out", "t", "--quiet")
check("truncated checkpoint refused", r.returncode == 1 and "truncated" in r.stderr, r.stderr)
corrupt = bytearray(data)
corrupt[len(data) - 20] ^= 0xFF
with open("corrupt.bin", "wb") as f:
    f.write(bytes(corrupt))
r = run("run", small, "--resume", "corrupt.bin", "--out", "t", "--quiet")
check("corrupted checkpoint refused", r.returncode == 1 and "corrupt" in r.stderr, r.stderr)
r = run("run", other, "--resume", "half_checkpoint.bin", "--out", "t", "--quiet")
check("checkpoint of another scenario refused",
      r.returncode == 1 and "another scenario" in r.stderr, r.stderr)
with open("notack.bin", "wb") as f:
    f.write(b"hello world, this is not a checkpoint at all")
r = run("run", small, "--resume", "notack.bin", "--out", "t", "--quiet")
check("not a checkpoint refused", r.returncode == 1 and "not a tridem checkpoint" in r.stderr,
      r.stderr)

# --- stop_when_at_rest ---------------------------------------------------------------------------
r = run("run", atrest, "--out", "rest", "--end-time", "5", "--quiet")
sr = summary("rest")
check("at rest: stops early", r.returncode == 0 and sr.get("status") == "at_rest"
      and sr.get("simulated_time", 9) < 5, (r.stderr, sr.get("status")))

# --- a step that reports trouble: non-zero exit, the message, summary and checkpoint written -----
blow = write("blow.toml", (SMALL % {"extra": "dt = 2e-3", "nz": 1, "ckpt": "0"}))
r = run("run", blow, "--out", "blow", "--quiet")
sb = summary("blow")
check("step trouble: exit 2 with the message", r.returncode == 2 and "time step" in r.stderr
      and sb.get("status") == "step_error" and "message" in sb
      and os.path.exists("blow/checkpoint.bin"), (r.returncode, r.stderr, sb.get("status")))

# --- SIGINT during a longer run ------------------------------------------------------------------
p = subprocess.Popen([tridem, "run", other, "--out", "sig", "--end-time", "50", "--threads", "1"],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
time.sleep(1.5)
p.send_signal(signal.SIGINT)
out, err = p.communicate(timeout=60)
si = summary("sig")
check("SIGINT: exit 130", p.returncode == 130, (p.returncode, err))
check("SIGINT: summary says interrupted", si.get("status") == "interrupted", si)
t_int = si.get("simulated_time", 0)
check("SIGINT: checkpoint exists", os.path.exists("sig/checkpoint.bin") and t_int > 0)
t_end = round(t_int + 0.02, 6)
r = run("run", other, "--resume", "sig/checkpoint.bin", "--end-time", str(t_end), "--quiet")
sres = summary("sig")
check("SIGINT: resumes", r.returncode == 0 and sres.get("status") == "end_time", r.stderr)
r = run("run", other, "--out", "sig_straight", "--end-time", str(t_end), "--quiet")
check("SIGINT: resumed = straight run",
      r.returncode == 0 and sres.get("state_hash") == summary("sig_straight").get("state_hash")
      and read("sig/traces.csv") == read("sig_straight/traces.csv"),
      (sres.get("state_hash"), summary("sig_straight").get("state_hash")))

# SIGTERM: 143.
p = subprocess.Popen([tridem, "run", other, "--out", "term", "--end-time", "50", "--quiet"],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
time.sleep(0.8)
p.send_signal(signal.SIGTERM)
p.communicate(timeout=60)
check("SIGTERM: exit 143, interrupted",
      p.returncode == 143 and summary("term").get("status") == "interrupted", p.returncode)

# --- --checkpoint-wall: a run killed without warning (SIGKILL: no handler runs) ----------------
# The scenario writes no checkpoints of its own (checkpoint_every = 0), so the only checkpoint a
# killed run can leave is one written for the wall time; resuming it gives the straight run.
nockpt = write("nockpt.toml", SMALL % {"extra": "", "nz": 2, "ckpt": "0"})
p = subprocess.Popen([tridem, "run", nockpt, "--out", "killed", "--end-time", "50",
                      "--checkpoint-wall", "0.3", "--quiet"],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
deadline = time.time() + 60
while not os.path.exists("killed/checkpoint.bin") and time.time() < deadline:
    time.sleep(0.1)
time.sleep(0.5)
p.send_signal(signal.SIGKILL)
p.communicate(timeout=60)
check("--checkpoint-wall: a killed run leaves a checkpoint",
      p.returncode == -signal.SIGKILL and os.path.exists("killed/checkpoint.bin"), p.returncode)
# Resumed (with another --checkpoint-wall: it is not part of the run) to 0.02 s past the
# checkpoint, which the resume names, and run straight to the same time.
r = run("run", nockpt, "--resume", "killed/checkpoint.bin", "--checkpoint-wall", "0",
        "--end-time", "1e-9")
m = re.search(r"resumed from \S+ at t = ([0-9.e+-]+) s", r.stderr)
t_kill = float(m.group(1)) if m else 0.0
check("--checkpoint-wall: the checkpoint is past the start", t_kill > 0, r.stderr)
t_end = str(round(t_kill + 0.02, 6))
r = run("run", nockpt, "--resume", "killed/checkpoint.bin", "--checkpoint-wall", "0",
        "--end-time", t_end, "--quiet")
sk = summary("killed")
r2 = run("run", nockpt, "--out", "killed_straight", "--end-time", t_end, "--quiet")
check("--checkpoint-wall: the killed run resumes to the straight run",
      r.returncode == 0 and r2.returncode == 0 and sk.get("status") == "end_time"
      and sk.get("state_hash") == summary("killed_straight").get("state_hash")
      and read("killed/traces.csv") == read("killed_straight/traces.csv"),
      (r.stderr, sk.get("state_hash"), summary("killed_straight").get("state_hash")))
check("--checkpoint-wall: a short run writes none (the default is 10 minutes)",
      not os.path.exists("killed_straight/checkpoint.bin"))
r = run("run", nockpt, "--checkpoint-wall", "-1", "--out", "t", "--quiet")
check("--checkpoint-wall -1 refused", r.returncode != 0 and "seconds >= 0" in r.stderr, r.stderr)

# --- a real example ------------------------------------------------------------------------------
hopper = os.path.join(source, "scenarios", "hopper_small.toml")
r = run("check", hopper)
check("hopper_small: check", r.returncode == 0 and "64 particles" in r.stdout, r.stdout + r.stderr)
r = run("run", hopper, "--end-time", "0.02", "--out", "hopper", "--quiet")
sh = summary("hopper")
check("hopper_small: runs", r.returncode == 0 and sh.get("status") == "end_time"
      and sh.get("steps", 0) > 0, r.stderr)
check("hopper_small: pvd and png", os.path.exists("hopper/snapshot.pvd")
      and read("hopper/final.png", "rb")[:8] == b"\x89PNG\r\n\x1a\n")


# --- the hopper series and metrics, --set ------------------------------------------------------
# hopper_small for 0.6 s with 3 x 3 x 2 spheres (--set): the series starts at t = 0 every
# 0.01 s; the discharged count never decreases and ends at the summary's; a checkpoint resume
# gives the same series as the straight run.
sets = ["--set", "lattice.count=[3,3,2]", "--set", "output.checkpoint_every=0.3"]
r = run("run", hopper, *sets, "--end-time", "0.6", "--out", "hs", "--quiet")
sh = summary("hs")
hj = sh.get("hopper", {})
rows = [line.split(",") for line in read("hs/hopper.csv").splitlines()] if os.path.exists(
    "hs/hopper.csv") else [[]]
check("hopper: runs with --set", r.returncode == 0 and sh.get("particles") == 18, r.stderr)
check("hopper.csv header", rows[0] == ["time", "discharged", "discharged_fraction", "spilled",
                                       "removed", "kinetic_energy",
                                       "translational_kinetic_energy", "dissipated_energy",
                                       "potential_energy"], rows[0])
times = [float(x[0]) for x in rows[1:]]
disc = [float(x[1]) for x in rows[1:]]
check("hopper.csv every 0.01 s from 0", len(times) == 61 and times[0] == 0
      and all(abs(b - a - 0.01) < 1e-4 for a, b in zip(times, times[1:])), times[:3])
check("hopper.csv discharge monotone, ends at the summary's",
      all(b >= a for a, b in zip(disc, disc[1:])) and disc[-1] == hj.get("discharged")
      and disc[-1] > 0, (disc[-1:], hj.get("discharged")))
check("hopper summary: metrics present",
      set(hj.get("symmetry", {})) == {"IEx", "IEm", "Mx", "Mm", "Varx", "Varm"}
      and abs(hj.get("outlet_over_max_extent", 0) - 0.05 / 0.011088) < 1e-3
      and hj.get("particles") == 18, hj)
# Energy budget: potential energy released = kinetic + dissipated + what the springs hold, so
# kinetic + dissipated never exceeds the release by more than the elastic energy (< 1e-4 J for
# a few overlaps of 0.5 mm at 1e4 N/m) while no sphere has left the domain.
e0 = float(rows[1][8])
bad = [x for x in rows[1:] if float(x[4]) == 0
       and float(x[5]) + float(x[7]) > e0 - float(x[8]) + 1e-4]
check("hopper.csv energy budget closes", not bad, bad[:2])
shutil.copy("hs/checkpoint.bin", "hs_ckpt.bin")
r = run("run", hopper, *sets, "--resume", "hs_ckpt.bin", "--end-time", "0.6", "--out", "hs",
        "--quiet")
r2 = run("run", hopper, *sets[:2], "--end-time", "0.6", "--out", "hs_other", "--quiet")
check("hopper.csv: resumed = straight", r.returncode == 0
      and read("hs/hopper.csv") == "".join(l + "\n" for l in map(",".join, rows)), r.stderr)
r = run("run", hopper, "--set", "lattice.count=[2,2,2]", "--resume", "hs_ckpt.bin", "--out", "t",
        "--quiet")
check("checkpoint with other --set refused", r.returncode == 1 and "another scenario" in r.stderr,
      r.stderr)
r = run("check", hopper, "--set", "lattice.radius=-1")
check("--set error names the --set", r.returncode == 1
      and "--set lattice.radius=-1: key 'lattice[0].radius': must be > 0" in r.stderr, r.stderr)

harness.finish()
