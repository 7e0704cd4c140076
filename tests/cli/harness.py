"""What the CLI test scripts share: a fresh work folder, running the tool, counting checks.

    from harness import Harness
    harness = Harness(sys.argv[1], sys.argv[2], timeout=300)
    r = harness.run("check", "file.toml")   # subprocess.CompletedProcess, text output
    harness.check("name", condition, detail)
    harness.finish()   # prints 'N passed, N failed', exits non-zero on a failure

The work folder is emptied and entered; `timeout` is each run's time limit in seconds.
"""
import os
import shutil
import subprocess
import sys


class Harness:
    def __init__(self, tridem, work, timeout):
        self.tridem, self.work = os.path.abspath(tridem), os.path.abspath(work)
        self.timeout = timeout
        shutil.rmtree(self.work, ignore_errors=True)
        os.makedirs(self.work)
        os.chdir(self.work)
        self.passed = self.failed = 0

    def run(self, *args, timeout=None):
        return subprocess.run([self.tridem, *args], capture_output=True, text=True,
                              timeout=timeout or self.timeout)

    def check(self, name, ok, detail=""):
        if ok:
            self.passed += 1
        else:
            self.failed += 1
            print(f"FAIL {name}: {detail}")

    def finish(self):
        print(f"{self.passed} passed, {self.failed} failed")
        sys.exit(1 if self.failed else 0)
