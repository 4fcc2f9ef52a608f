"""Run ``ancf-plate`` in a subprocess under resource limits, and report its exit code, output and peak memory.

The limits: CPU_SECONDS of CPU time (the kernel ends a runaway run; a wall-clock guard of
WALL_SECONDS, or the CPU budget where a test grants more, catches a run that blocks), ADDRESS_SPACE bytes of address space (a run that
allocates without bound fails fast instead of taking the machine).  The peak resident memory is
the child's own ru_maxrss (os.wait4), not the test process's.
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CPU_SECONDS = 10
WALL_SECONDS = 120
ADDRESS_SPACE = 8 << 30


@dataclass
class Finished:
    code: int  # exit code; -N for signal N
    stdout: str
    stderr: str
    max_rss: int  # bytes
    killed: bool  # by the wall-clock guard

    def error_lines(self):
        return [ln for ln in self.stderr.splitlines() if ln.strip()]


def _limits(cpu_seconds):
    def apply():
        resource.setrlimit(resource.RLIMIT_CPU, (cpu_seconds, cpu_seconds + 5))
        resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))
    return apply


def run_cli(args, prefix=(), env=None, cwd=None, cpu_seconds=CPU_SECONDS):
    """``prefix`` + python -m formulation.cli ``args``, limited; returns a Finished."""
    cmd = [*prefix, sys.executable, "-m", "formulation.cli", *map(str, args)]
    # PYTHONPATH: this checkout's packages also when cwd is elsewhere
    full_env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(REPO), **(env or {})}
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(cmd, cwd=cwd or REPO, env=full_env, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                preexec_fn=_limits(cpu_seconds), start_new_session=True)
        # a run granted more CPU time gets as much wall time: a 2-rank run on a loaded machine took
        # over 120 s of wall time inside its 300 s CPU budget (Debian 13, load 10)
        deadline, killed = time.monotonic() + max(WALL_SECONDS, cpu_seconds), False
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() > deadline and not killed:
                os.killpg(proc.pid, signal.SIGKILL)
                killed = True
            time.sleep(0.02)
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return Finished(proc.returncode, out.read(), err.read(), usage.ru_maxrss * 1024, killed)
