"""Issue 31 class 4, the environment and Dask faults: no writable numba cache,
MPLBACKEND=bogus, a broken Dask configuration, no loopback interface, the
scheduler killed mid-run. Each ends with one `error:` line (exit 2) or runs on
a working fallback with one warning, never with a traceback. The runs are
subprocesses: the faults act at import time, or on the real standard streams."""

import os
import shutil
import signal
import socket
import subprocess
import sys
import time

import pytest

from impact_drake.paths import DIAGRAMS_DIR, REPO_ROOT

SCENARIO = str(DIAGRAMS_DIR / "reference_impact.yaml")
#: A run of the package's CLI (or of `program`) in a fresh interpreter.
CLI = "import sys; from impact_drake.cli import main; sys.exit(main(sys.argv[1:]))"
#: Three trivial jobs on a two-worker LocalCluster: the Dask start alone.
RUN_JOBS = ("import sys\nfrom impact_drake.batch.executor import RunJobs\n"
            "from impact_drake.errors import ImpactDrakeError\n"
            "try:\n    print(RunJobs(abs, [-1, -2, -3], num_workers=2))\n"
            "except ImpactDrakeError as error:\n"
            "    print(f'error: {error}', file=sys.stderr)\n    sys.exit(2)\n")


def _run(program, *args, env=None, cwd=REPO_ROOT, timeout=300):
    environment = {**os.environ, **(env or {})}
    environment.pop("IMPACT_DRAKE_NO_NUMBA_CACHE_SAID", None)
    return subprocess.run([sys.executable, "-c", program, *args], cwd=cwd, env=environment,
                          capture_output=True, text=True, timeout=timeout)


def _simulate(out, env=None, cwd=REPO_ROOT):
    return _run(CLI, "simulate", SCENARIO, "--duration", "0.05", "--no-record",
                "--out", str(out), env=env, cwd=cwd)


def _assert_one_error_line(result, *fragments):
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1, result.stderr
    for fragment in fragments:
        assert fragment in errors[0]


def _unwritable(tmp_path):
    """Cache locations under a regular file: not creatable, even for root."""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    return {"NUMBA_CACHE_DIR": str(blocker / "numba"), "XDG_CACHE_HOME": str(blocker / "cache"),
            "HOME": str(blocker / "home"), "MPLCONFIGDIR": str(tmp_path / "mpl")}


def _assert_numpy_fallback(result, out):
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    warnings = [line for line in result.stderr.splitlines() if "numba" in line]
    assert len(warnings) == 1 and warnings[0].startswith("warning: numba finds no writable "
                                                         "cache directory")
    assert (out / "reference_impact.summary.json").is_file()


def test_environment_no_numba_cache_only_numbas_user_locators(tmp_path):
    """NUMBA_CACHE_DIR and the user's cache directory unwritable, and numba
    told to look nowhere else (its in-tree cache stands for a read-only
    checkout): the import of the kernels failed with RuntimeError."""
    env = {**_unwritable(tmp_path),
           "NUMBA_CACHE_LOCATOR_CLASSES": "UserProvidedCacheLocator,UserWideCacheLocator"}
    _assert_numpy_fallback(_simulate(tmp_path / "out", env), tmp_path / "out")


def test_environment_no_numba_cache_anywhere_a_checkout_without_pycache(tmp_path):
    """A copy of the package whose impact/__pycache__ cannot be a directory
    (numba's in-tree cache), with NUMBA_CACHE_DIR, HOME and XDG_CACHE_HOME
    unwritable too: numba's own search, no setting of it."""
    copy = tmp_path / "checkout"
    shutil.copytree(REPO_ROOT / "impact_drake", copy / "impact_drake",
                    ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "impact_drake" / "impact" / "__pycache__").write_text("")
    env = {**_unwritable(tmp_path), "PYTHONPATH": str(copy)}
    probe = _run("import impact_drake; print(impact_drake.__file__)", env=env, cwd=tmp_path)
    assert probe.stdout.startswith(str(copy))  # the copy is the package imported
    _assert_numpy_fallback(_simulate(tmp_path / "out", env, cwd=tmp_path), tmp_path / "out")


def test_environment_mplbackend_bogus_a_whole_run(tmp_path):
    result = _simulate(tmp_path / "out", {"MPLBACKEND": "bogus"})
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert "warning: MPLBACKEND='bogus' is ignored" in result.stderr
    assert (tmp_path / "out" / "reference_impact.contact_force.png").is_file()


#: What a command does before it plots: the CLI's entry, then a plot module.
PLOT_IMPORT = ("import sys\nfrom impact_drake import cli\ncli._plots_with_agg()\n"
               "import impact_drake.single_arm.plots\nimport matplotlib\n"
               "print(matplotlib.get_backend())\n")


@pytest.mark.parametrize("backend, warned", [("module://no_such_backend", True),
                                             ("BOGUS", True), ("agg", False), ("Agg", False)])
def test_environment_mplbackend_the_plots_import_with_agg(backend, warned):
    result = _run(PLOT_IMPORT, env={"MPLBACKEND": backend}, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().lower() == "agg"
    assert ("MPLBACKEND" in result.stderr) == warned


@pytest.mark.parametrize("text", ["distributed:\n  comm: {{{\n  - [\n", "a: b: c\n"])
def test_environment_broken_dask_configuration_file(tmp_path, text):
    (tmp_path / "broken.yaml").write_text(text)
    result = _run(RUN_JOBS, env={"DASK_CONFIG": str(tmp_path)}, timeout=60)
    _assert_one_error_line(result, "Dask's configuration", "broken.yaml", "malformed")


@pytest.mark.parametrize("name, value", [("CONNECT", "bogus"), ("TCP", "10 parsecs")])
def test_environment_bogus_dask_timeout_variable(name, value):
    start = time.perf_counter()
    result = _run(RUN_JOBS, env={f"DASK_DISTRIBUTED__COMM__TIMEOUTS__{name}": value},
                  timeout=60)
    _assert_one_error_line(result, f"distributed.comm.timeouts.{name.lower()}",
                           f"DASK_DISTRIBUTED__COMM__TIMEOUTS__{name}")
    assert time.perf_counter() - start < 20  # before the cluster's start, not after its fall


def _no_loopback():
    """The command prefix of a new network namespace (loopback down), or None."""
    if shutil.which("unshare") is None:
        return None
    probe = subprocess.run(["unshare", "-n", "true"], capture_output=True)
    return ["unshare", "-n"] if probe.returncode == 0 else None


@pytest.mark.skipif(_no_loopback() is None,
                    reason="needs `unshare -n` (a network namespace) to take the loopback away")
@pytest.mark.parametrize("argv", [
    ["-c", RUN_JOBS],
    pytest.param(["-c", CLI, "sweep", str(DIAGRAMS_DIR / "benchmark.yaml"), "--repetitions",
                  "1", "--jobs", "2", "--out", "OUT"], marks=pytest.mark.slow),
], ids=["run_jobs", "sweep"])
def test_environment_no_loopback_interface(tmp_path, argv):
    argv = [str(tmp_path / "out") if a == "OUT" else a for a in argv]
    start = time.perf_counter()
    result = subprocess.run([*_no_loopback(), sys.executable, *argv], cwd=REPO_ROOT,
                            capture_output=True, text=True, timeout=120)
    _assert_one_error_line(result, "loopback", "127.0.0.1", "--jobs 1")
    assert time.perf_counter() - start < 30  # it took 60 s, then a traceback
    assert not (tmp_path / "out").exists()


def _free_port():
    with socket.create_server(("127.0.0.1", 0)) as server:
        return server.getsockname()[1]


@pytest.mark.slow  # a real `dask scheduler` and `dask worker`
@pytest.mark.parametrize("kill", [signal.SIGKILL, signal.SIGTERM])
def test_dask_faults_scheduler_killed_mid_run(tmp_path, kill):
    """An existing scheduler killed while its 40 jobs run: one error line
    naming it, exit 2, no FuturesCancelledError and no reconnect tracebacks."""
    port = _free_port()
    address, dask = f"tcp://127.0.0.1:{port}", str(REPO_ROOT / ".venv" / "bin" / "dask")
    if not os.path.exists(dask):
        dask = shutil.which("dask")
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port",
                                  str(port), "--no-dashboard"], stderr=subprocess.DEVNULL)
    worker = subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--no-dashboard"],
                              stderr=subprocess.DEVNULL)
    program = ("import sys, time\nfrom impact_drake.batch.executor import RunJobs\n"
               "from impact_drake.errors import ImpactDrakeError\n"
               "try:\n"
               f"    RunJobs(time.sleep, [0.5] * 40, scheduler={address!r}, progress='jobs')\n"
               "except ImpactDrakeError as error:\n"
               "    print(f'error: {error}', file=sys.stderr)\n    sys.exit(2)\n")
    run = subprocess.Popen([sys.executable, "-c", program], cwd=REPO_ROOT, text=True,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        time.sleep(8)  # 40 jobs of 0.5 s on one worker: 20 s, so this is mid-run
        scheduler.send_signal(kill)
        _, err = run.communicate(timeout=120)
    finally:
        for process in (run, worker, scheduler):
            process.kill()
            process.wait()
    result = subprocess.CompletedProcess(run.args, run.returncode, "", err)
    _assert_one_error_line(result, f"--scheduler '{address}'", "lost mid-run")
    assert "FuturesCancelledError" not in err and "CommClosedError" not in err
