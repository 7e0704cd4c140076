#!/usr/bin/env python3
"""`tridem study symmetry` as a user runs it: tables, pictures, mirror symmetry of the uniform
sphere lattice, the same table on 1 and 2 threads, reuse of finished runs, errors.

Usage: test_study_command.py TRIDEM_BINARY WORK_DIR
Prints 'N passed, N failed'; exits non-zero on a failure.
"""
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time

from harness import Harness

harness = Harness(sys.argv[1], sys.argv[2], timeout=600)
tridem, run, check = harness.tridem, harness.run, harness.check


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


PNG = b"\x89PNG\r\n\x1a\n"


def is_png(path):
    return os.path.exists(path) and open(path, "rb").read(8) == PNG


# --- the uniform sphere lattice of --quick: mirror-symmetric to round-off (SPEC §5, §6) ----------
r = run("study", "symmetry", "--quick", "--variants", "sphere", "--out", "quick")
check("quick sphere: exit 0", r.returncode == 0, r.stderr[-2000:])
q = rows("quick/symmetry.csv") if os.path.exists("quick/symmetry.csv") else []
check("quick sphere: one row, 27 particles", len(q) == 1 and q[0]["particles"] == "27", q)
if q:
    # 27 centres of |x| < 0.2 m summed: round-off below 27 * 0.2 * 2^-53 ~ 6e-16 m.
    check("quick sphere: |IEx|, |IEm| at round-off",
          abs(float(q[0]["IEx"])) < 1.5e-15 and abs(float(q[0]["IEm"])) < 1.5e-15, q[0])
    check("quick sphere: study's values beside ours", float(q[0]["study_Mx"]) == 0.064117, q[0])
    check("quick sphere: deterministic variant runs once", q[0]["runs"] == "1", q[0]["runs"])
xs = [float(line.split(",")[0]) for line in open("quick/sphere/run/final_x.csv").read().split()[1:]]
check("quick sphere: the x positions are mirror images",
      sorted(xs) == sorted(-x for x in xs) and len(xs) > 0, xs[:6])

# --- a tiny study of two variants on 1 and 2 threads: the same table ----------------------------
tiny = ["study", "symmetry", "--particles", "8", "--seeds", "2", "--end-time", "0.4",
        "--variants", "sphere,triangle_nonuniform"]
r1 = run(*tiny, "--threads", "1", "--out", "t1")
r2 = run(*tiny, "--threads", "2", "--out", "t2")
check("tiny: exit 0", r1.returncode == 0 and r2.returncode == 0, r1.stderr[-2000:] + r2.stderr[-2000:])
a = rows("t1/symmetry.csv") if os.path.exists("t1/symmetry.csv") else []
b = rows("t2/symmetry.csv") if os.path.exists("t2/symmetry.csv") else []
strip = lambda t: [{k: v for k, v in row.items() if not k.startswith("wall_time")} for row in t]
check("tiny: two rows, the study's order", [x["variant"] for x in a] == ["Sphere", "*Triangle"], a)
check("tiny: same table on 1 and 2 threads", strip(a) == strip(b) and a, (strip(a), strip(b)))
check("tiny: two seeds for the random variant", a and a[1]["runs"] == "2", a)
md = open("t1/symmetry.md").read() if os.path.exists("t1/symmetry.md") else ""
check("tiny: symmetry.md has both tables and the published values",
      "## Table 3.1 — tridem" in md and "## Table 3.1 — the study" in md
      and "-0.006890" in md and "Why our numbers differ" in md, md[:300])
check("tiny: pictures", is_png("t1/piles.png") and is_png("t1/histograms.png"))
for d in ["t1/sphere/run", "t1/triangle_nonuniform/seed1", "t1/triangle_nonuniform/seed2"]:
    s = json.load(open(d + "/summary.json")) if os.path.exists(d + "/summary.json") else {}
    check(f"tiny: {d} has its outputs", s.get("hopper") and os.path.exists(d + "/hopper.csv")
          and os.path.exists(d + "/snapshot.pvd") and is_png(d + "/final.png"), d)
check("tiny: the two seeds differ", open("t1/triangle_nonuniform/seed1/final_x.csv").read()
      != open("t1/triangle_nonuniform/seed2/final_x.csv").read())

# Run again: finished runs are reused, the table is the same (also with another
# --checkpoint-wall, which is not an input of a run).
r = run(*tiny, "--threads", "1", "--out", "t1", "--checkpoint-wall", "5")
check("rerun: reuses the finished runs", r.returncode == 0 and r.stderr.count("reused") == 3,
      r.stderr[-1000:])
check("rerun: same table", strip(rows("t1/symmetry.csv")) == strip(a))

# --report: the tables of the finished runs, running nothing. With a third seed asked for, the
# rows are those of the two finished seeds, and the missing one is named, not run.
r = run(*[x if x != "2" else "3" for x in tiny], "--report", "--out", "t1")
md = open("t1/symmetry.md").read() if os.path.exists("t1/symmetry.md") else ""
check("report: exit 0, runs nothing", r.returncode == 0 and "resumed" not in r.stderr
      and not os.path.exists("t1/triangle_nonuniform/seed3"), r.stderr[-1000:])
check("report: the finished runs' table", strip(rows("t1/symmetry.csv")) == strip(a))
check("report: names what is not finished", "A report of the runs finished so far" in md
      and "*Triangle (1 of its runs)" in md, md[:600])
r = run(*tiny, "--report", "--out", "nowhere")
check("report: no study folder named", r.returncode == 1 and "no study in nowhere" in r.stderr,
      r.stderr)

# --seed K: only seed K of each variant runs (a variant without random input runs as seed 1);
# two processes sharing --out run a study's seeds side by side. Seed 2 alone gives the very run
# of the whole study's seed 2; the whole study afterwards reuses it and gives the same table.
r = run(*tiny, "--threads", "1", "--out", "sp", "--seed", "2")
check("seed 2: exit 0, runs only seed 2", r.returncode == 0
      and os.path.exists("sp/triangle_nonuniform/seed2/final_x.csv")
      and not os.path.exists("sp/triangle_nonuniform/seed1")
      and not os.path.exists("sp/sphere/run"), r.stderr[-1000:])
check("seed 2: the same run as the whole study's seed 2",
      os.path.exists("sp/triangle_nonuniform/seed2/final_x.csv")
      and open("sp/triangle_nonuniform/seed2/final_x.csv").read()
      == open("t1/triangle_nonuniform/seed2/final_x.csv").read())
md = open("sp/symmetry.md").read() if os.path.exists("sp/symmetry.md") else ""
check("seed 2: says what it ran and what is left out", "`--seed 2`" in md
      and "*Triangle (1 of its runs)" in md and "Sphere (all)" in md, md[:600])
r = run(*tiny, "--threads", "1", "--out", "sp")
check("seed 2, then all: reuses seed 2, same table", r.returncode == 0
      and r.stderr.count("reused") == 1 and strip(rows("sp/symmetry.csv")) == strip(a),
      r.stderr[-1000:])
r = run(*tiny, "--out", "sp", "--seed", "3")
check("--seed beyond --seeds refused", r.returncode == 1 and "--seed 3 is beyond --seeds 2"
      in r.stderr, r.stderr)
r = run(*[x if x != "sphere,triangle_nonuniform" else "sphere" for x in tiny], "--out", "sp2",
        "--seed", "2")
check("--seed 2 of a variant without random input: nothing to run, said", r.returncode == 1
      and "runs only as seed 1" in r.stderr, r.stderr)

# Interrupted: SIGINT during a run leaves its checkpoint; the same command continues from it
# and ends with the table a straight study gives.
one = ["study", "symmetry", "--particles", "8", "--seeds", "1", "--end-time", "1.0", "--threads",
       "1", "--variants", "triangle_nonuniform"]
p = subprocess.Popen([tridem, *one, "--out", "int"],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
deadline = time.time() + 120
while time.time() < deadline and not os.path.exists("int/triangle_nonuniform/seed1/snapshot.pvd"):
    time.sleep(0.2)
time.sleep(1.0)
p.send_signal(signal.SIGINT)
out, err = p.communicate(timeout=120)
check("interrupted: exit 130 and says how to continue", p.returncode == 130
      and "run the same command again" in err, (p.returncode, err[-500:]))
r = run(*one, "--report", "--out", "int")
check("interrupted: --report finds no finished run", r.returncode == 1
      and "no finished run in int" in r.stderr, r.stderr[-500:])
r = run(*one, "--out", "int")
s = run(*one, "--out", "straight")
check("interrupted: resumes from the checkpoint", r.returncode == 0 and "resumed from" in r.stderr,
      r.stderr[-1000:])
check("interrupted: same table as a straight study", s.returncode == 0
      and strip(rows("int/symmetry.csv")) == strip(rows("straight/symmetry.csv")))

# --- errors --------------------------------------------------------------------------------------
r = run("study", "symmetry", "--variants", "cubes", "--out", "e")
check("unknown variant named", r.returncode == 1 and "unknown variant 'cubes'" in r.stderr
      and "triangle60" in r.stderr, r.stderr)
r = run("study", "symmetry", "--seeds", "0", "--out", "e")
check("--seeds 0 refused", r.returncode != 0 and "seeds" in r.stderr, r.stderr)
r = run("study", "symmetry", "--particles", "-5", "--out", "e")
check("--particles -5 refused", r.returncode != 0 and "particles" in r.stderr, r.stderr)

harness.finish()
