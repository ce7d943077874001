"""Issue 31, the soak that covers impacts: 20 back-to-back `simulate` runs,
each with an impact, in one process, give identical summaries (every value
but the timing ones) and a bounded peak RSS; a 100-impact sweep with a worker
killed with SIGKILL in the middle of it gives the same results.json as a clean
one. About 6 minutes on two busy cores, so it runs only when asked:
IMPACT_DRAKE_SOAK=1 (the figures measured are in docs/output.md)."""

import json
import os
import re
import resource
import signal
import subprocess
import sys
import time

import pytest

from impact_drake.cli import main
from impact_drake.paths import DIAGRAMS_DIR, REPO_ROOT

pytestmark = [pytest.mark.slow, pytest.mark.skipif(
    os.environ.get("IMPACT_DRAKE_SOAK") != "1",
    reason="the soak takes about 6 min; IMPACT_DRAKE_SOAK=1 runs it")]

#: The keys that time the run rather than describe it.
TIMING = ("wall_time", "real_time_factor", "controller_step_ms_median",
          "controller_step_ms_p99", "run")
RUNS, SWEEP_REPETITIONS = 20, 4  # 4 repetitions of the benchmark's 25 cells: 100 impacts


def _without_timing(value):
    if isinstance(value, dict):
        return {k: _without_timing(v) for k, v in value.items() if k not in TIMING}
    if isinstance(value, list):
        return [_without_timing(v) for v in value]
    return value


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def test_soak_twenty_back_to_back_runs_each_with_an_impact(tmp_path, capsys, no_meshcat):
    summaries, peaks = [], []
    for i in range(RUNS):
        out = tmp_path / f"run{i}"
        assert main(["simulate", str(DIAGRAMS_DIR / "reference_impact.yaml"), "--no-record",
                     "--out", str(out)]) == 0
        capsys.readouterr()
        summary = json.loads((out / "reference_impact.summary.json").read_text())
        assert summary["impact_detected"] is True
        summaries.append(_without_timing(summary))
        peaks.append(_peak_rss_mb())
    print(f"\npeak RSS after run 1, 10, 20: {peaks[0]:.0f}, {peaks[9]:.0f}, {peaks[-1]:.0f} MB",
          file=sys.__stderr__)
    assert all(summary == summaries[0] for summary in summaries[1:])
    # Measured: 346, 423, 464 MB. Each run leaves its Diagrams alive (pydrake
    # keeps a diagram with Python LeafSystems: RobotLocomotion/drake#22515,
    # #23161), about 4 MB a run once warm. The bound, 10 MB a run, is 2.5x
    # that, so that the test fails when the retention grows.
    assert peaks[-1] - peaks[9] < 10 * 10.0


def _descendants(pid: int) -> list[int]:
    children = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True,
                              text=True).stdout.split()
    return [int(c) for c in children] + [d for c in children for d in _descendants(int(c))]


def _sweep(out, kill_after: int | None = None):
    """The sweep as a user runs it; with `kill_after`, SIGKILL to one worker
    process once that many impacts are done. Returns (results.json without
    timing, stderr)."""
    program = "import sys; from impact_drake.cli import main; sys.exit(main(sys.argv[1:]))"
    process = subprocess.Popen(
        [sys.executable, "-c", program, "sweep", str(DIAGRAMS_DIR / "benchmark.yaml"),
         "--repetitions", str(SWEEP_REPETITIONS), "--jobs", "2", "--out", str(out)],
        cwd=REPO_ROOT, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL)
    err, killed = b"", None
    while process.poll() is None:
        err += os.read(process.stderr.fileno(), 4096)
        done = [int(count) for count in re.findall(rb"\] (\d+)/\d+,", err)]
        if kill_after is not None and killed is None and done and done[-1] >= kill_after:
            workers = [p for p in _descendants(process.pid)
                       if b"spawn_main" in open(f"/proc/{p}/cmdline", "rb").read()]
            if workers:
                killed = workers[-1]
                os.kill(killed, signal.SIGKILL)
    err += process.stderr.read()
    assert process.returncode == 0, err.decode(errors="replace")
    assert kill_after is None or killed is not None
    return _without_timing(json.loads((out / "results.json").read_text())), err


def test_soak_a_sweep_with_a_worker_killed_during_an_impact_equals_a_clean_one(tmp_path):
    start = time.perf_counter()
    clean, _ = _sweep(tmp_path / "clean")
    clean_time = time.perf_counter() - start
    killed, err = _sweep(tmp_path / "killed", kill_after=30)
    killed_time = time.perf_counter() - start - clean_time
    print(f"\nclean sweep {clean_time:.0f} s, killed sweep {killed_time:.0f} s",
          file=sys.__stderr__)
    assert b"Traceback" not in err
    assert killed == clean
