#!/usr/bin/env python3
"""The benchmarks run as a user runs them (a smoke test, not a timing): hopper_bench gives the
same state hash on 1 and 2 threads, writes its CSV, reuses a saved state, alternates rounds of
thread counts and names bad input;
memory_bench prints a positive size per body, a shared shape costing less than shapes of their
own; cores_probe prints its three figures.

    smoke_test.py HOPPER_BENCH MEMORY_BENCH SOURCE_DIR WORK_DIR [CORES_PROBE]
"""
import csv
import os
import re
import shutil
import subprocess
import sys

hopper_bench, memory_bench, source, work = sys.argv[1:5]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
scenario = os.path.join(source, "scenarios", "hopper_small.toml")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def run(*args):
    return subprocess.run(args, capture_output=True, text=True, timeout=600)


csv_path = os.path.join(work, "h.csv")
state = os.path.join(work, "s.state")
args = [hopper_bench, "--from", "0.05", "--steps", "40", "--threads", "1,2", "--csv", csv_path,
        "--state", state, "--label", "small", scenario]
first = run(*args)
check(first.returncode == 0, f"hopper_bench runs: {first.stderr}")
rows = list(csv.DictReader(open(csv_path))) if os.path.exists(csv_path) else []
check(len(rows) == 2, "one CSV row per thread count")
if len(rows) == 2:
    check(rows[0]["state_hash"] == rows[1]["state_hash"], "same state hash on 1 and 2 threads")
    check(float(rows[0]["ms_per_step"]) > 0 and int(rows[0]["particles"]) > 0, "positive figures")
    check(float(rows[0]["peak_rss_mib"]) > 0, "peak memory reported")
check(os.path.exists(state), "--state writes the state")
second = run(*args)
check(second.returncode == 0 and "read from" in second.stderr, "--state is read back")
rows2 = list(csv.DictReader(open(csv_path)))
check(len(rows2) == 4 and rows2[2]["state_hash"] == rows[0]["state_hash"],
      "the saved state continues to the same hash")
rounds_csv = os.path.join(work, "rounds.csv")
third = run(hopper_bench, "--from", "0.05", "--steps", "10", "--threads", "1,2", "--rounds", "2",
            "--csv", rounds_csv, "--state", state, scenario)
check(third.returncode == 0, f"hopper_bench --rounds runs: {third.stderr}")
check(third.stdout.count("(round 2)") == 2 and third.stdout.count("fastest of 2") == 2,
      f"--rounds 2 times each thread count twice and prints the fastest: {third.stdout}")
check("2 threads: " in third.stdout and "x the speed of 1" in third.stdout,
      "the speed-up over one thread is printed")
rows3 = list(csv.DictReader(open(rounds_csv))) if os.path.exists(rounds_csv) else []
check(len(rows3) == 2 and [r["threads"] for r in rows3] == ["1", "2"],
      "--rounds writes one CSV row per thread count")
bad = run(hopper_bench, "--rounds", "0", scenario)
check(bad.returncode != 0 and "--rounds" in bad.stderr, "a bad round count is named")
bad = run(hopper_bench, "--from", "0.2", "--steps", "5", "--state", state, scenario)
check(bad.returncode != 0 and "not --from" in bad.stderr, f"a state at another time is refused: {bad.stderr}")
bad = run(hopper_bench, "--bogus", scenario)
check(bad.returncode != 0 and "unknown option --bogus" in bad.stderr, "unknown options are named")
bad = run(hopper_bench, "--threads", "1,x", scenario)
check(bad.returncode != 0 and "--threads" in bad.stderr, "a bad thread list is named")
bad = run(hopper_bench, "--from", "soon", scenario)
check(bad.returncode != 0 and "--from: 'soon' is not a number" in bad.stderr, "a bad number is named")
bad = run(hopper_bench, os.path.join(work, "missing.toml"))
check(bad.returncode != 0 and "missing.toml" in bad.stderr, "a missing scenario is named")

mem = run(memory_bench, "300", "20")
if os.environ.get("TRIDEM_SANITIZED") == "1":
    # A sanitizer's allocator hides the heap from glibc's counters: memory_bench must say so.
    check(mem.returncode == 2 and "do not see this build's allocations" in mem.stderr,
          f"memory_bench refuses to measure under a sanitizer: {mem.returncode} {mem.stderr}")
else:
    check(mem.returncode == 0, f"memory_bench runs: {mem.stderr}")
    sizes = [float(x) for x in re.findall(r"(\d+) bytes", mem.stdout)]
    check(len(sizes) == 3 and all(s > 0 for s in sizes), f"three positive sizes: {mem.stdout}")
    if len(sizes) == 3:
        check(sizes[1] < sizes[2], "a copy of a shared shape costs less than a shape of its own")
bad = run(memory_bench, "0")
check(bad.returncode != 0, "memory_bench refuses N = 0")

if len(sys.argv) > 5:
    probe = run(sys.argv[5])
    m = re.search(r"compute ([\d.]+)x on 2 threads, ping-pong (\d+) ns, rewrite ([\d.]+)x",
                  probe.stdout)
    check(probe.returncode == 0 and (m or "one core" in probe.stdout),
          f"cores_probe prints its figures: {probe.stdout} {probe.stderr}")
    if m:
        check(all(float(g) > 0 for g in m.groups()), f"positive figures: {probe.stdout}")

print("ok" if not failures else f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
