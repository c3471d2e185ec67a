"""Who runs a study's jobs: Ray (default) or local processes.

A job is one run: ``train`` with one thread, then its checkpoint evaluation, then ``done.json`` (the
job writes it, so a restarted study never re-runs a finished run; an unfinished one resumes from its
checkpoints). Results and checkpoints stay in the run folder under the study's ``out``.

- ``run_ray``: each job a Ray task asking for 1 CPU (and ``gpus_per_run`` GPUs), on a local Ray instance
  with ``jobs`` CPUs or on the cluster at ``address`` (its nodes must see the study folder, e.g. a shared
  filesystem, and have this workspace installed).
- ``run_queue``: the same jobs as local processes, ``jobs`` at a time, each leading its own process group
  (its id in running.pid), so two queues, or a queue and a hand-started run, share the cores.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path
from typing import Dict, List, Optional

from .study_spec import _rank, runs_of


def train_command(spec: Dict, run: Dict) -> List[str]:
    cmd = [
        sys.executable,
        "-u",
        "-m",
        "efgcl_train.cli",
        "--task",
        spec["task"],
        "--seed",
        str(run["seed"]),
        "--iterations",
        str(spec["iterations"]),
        "--budget",
        str(spec["budget_s"]),
        "--log-dir",
        str(run["dir"]),
        "--set",
        "threads=1",
    ]
    for key, value in run["set"].items():
        cmd += ["--set", f"{key}={json.dumps(value)}"]  # JSON is YAML: cli parses it back
    return cmd


def _alive(pid: int) -> bool:
    """Whether a run's job still lives. Jobs lead their own process group (train, then evaluate),
    so the group outlives a killed wrapper and a restarted queue never trains the same folder twice."""
    for probe in (os.killpg, os.kill):
        try:
            probe(pid, 0)
            return True
        except OSError:
            continue
    return False


# ------------------------------------------------------------------ the queue
def run_queue(specs: List[Dict], jobs: int = 2, only: Optional[List[str]] = None) -> None:
    """Train (then evaluate) every run not yet done, in the specs' order, `jobs` processes at a time.

    A run being trained by a process outside this queue (a live running.pid) is skipped and
    counts against `jobs`, so two queues, or a queue and a hand-started run, share the cores."""
    pending = pending_runs(specs, only)
    watched = [run["dir"] for _, run in pending]
    active: List = []
    env = dict(os.environ, **JOB_ENV)

    def external() -> int:
        ours = {p.pid for p, *_ in active}
        n = 0
        for d in watched:
            f = d / "running.pid"
            if f.exists() and int(f.read_text()) not in ours and _alive(int(f.read_text())):
                n += 1
        return n

    while pending or active:
        i = 0
        while i < len(pending) and len(active) + external() < jobs:
            spec, run = pending[i]
            pid_file = run["dir"] / "running.pid"
            if pid_file.exists() and _alive(int(pid_file.read_text())):
                i += 1  # someone else trains it: look again later
                continue
            pending.pop(i)
            run["dir"].mkdir(parents=True, exist_ok=True)
            log = open(run["dir"] / "train.log", "a")
            proc = subprocess.Popen(
                ["bash", "-c", job_command(spec, run)],
                stdout=log,
                stderr=subprocess.STDOUT,
                env=env,
                start_new_session=True,
            )
            pid_file.write_text(str(proc.pid))
            print(f"[study] started {run['dir']} (pid {proc.pid})", flush=True)
            active.append((proc, run, log, time.time()))
        if not active and pending and all((r["dir"] / "running.pid").exists() for _, r in pending):
            time.sleep(30)  # only runs owned by others are left
        time.sleep(5)
        for item in list(active):
            proc, run, log, t0 = item
            if proc.poll() is None:
                continue
            log.close()
            active.remove(item)
            (run["dir"] / "running.pid").unlink(missing_ok=True)
            if proc.returncode == 0:
                print(f"[study] finished {run['dir']} in {time.time() - t0:.0f} s", flush=True)
            else:
                print(
                    f"[study] FAILED {run['dir']} (exit {proc.returncode}); see {run['dir'] / 'train.log'}", flush=True
                )


def _quote(text: str) -> str:
    return shlex.quote(text)


def job_command(spec: Dict, run: Dict) -> str:
    """The shell line of one run's job: train, evaluate, mark done."""
    train = " ".join(_quote(c) for c in train_command(spec, run))
    evaluate = " ".join(
        _quote(c)
        for c in [sys.executable, "-u", "-m", "efgcl_train.study", spec["path"], "--eval-run", str(run["dir"])]
    )
    return f"{train} && {evaluate} && echo '{{\"returncode\": 0}}' > {_quote(str(run['dir'] / 'done.json'))}"


JOB_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def pending_runs(specs: List[Dict], only: Optional[List[str]]) -> List:
    """(spec, run) of every run not yet done, in --only's order (else the specs' order)."""
    pending = []
    for spec in specs:
        for run in runs_of(spec):
            rank = _rank(spec, run, only)
            if rank is None:
                continue
            if (run["dir"] / "done.json").exists() or any(r["dir"] == run["dir"] for _, r, _ in pending):
                continue
            pending.append((spec, run, rank))
    pending.sort(key=lambda item: item[2])
    return [(spec, run) for spec, run, _ in pending]


def adopt_priority(nice: Optional[int], log, tool: str, job: str, instead: str) -> None:
    """A Ray task's process at its submitter's priority ``nice`` (Ray starts its workers at nice 15) where it may
    lower its niceness (root, CAP_SYS_NICE); ``log`` says which it got. Campaigns' Ray jobs take it too."""
    own = os.getpriority(os.PRIO_PROCESS, 0)
    if nice is None or nice >= own:
        return
    try:
        os.setpriority(os.PRIO_PROCESS, 0, nice)  # what the task starts inherits it
        log.write(f"[{tool}] Ray worker at nice {own}: this {job} at the {tool}'s nice {nice}\n")
    except PermissionError:
        log.write(
            f"[{tool}] Ray worker at nice {own}, not allowed to run at the {tool}'s nice {nice}: this {job} "
            f"gets a small share of a busy machine ({instead}, or Ray with CAP_SYS_NICE)\n"
        )
    log.flush()


def _run_job(line: str, folder: str, nice: Optional[int] = None) -> int:
    """One job, where Ray placed it: the shell line with its log in the run folder. ``nice``: the priority to
    run it at (the study's own): Ray starts its workers at nice 15, where beside any busy process a run got a
    few % of a core; a worker may lower its niceness back only with the privilege to (root, CAP_SYS_NICE), and
    the log says which it got."""
    Path(folder).mkdir(parents=True, exist_ok=True)
    with open(Path(folder) / "train.log", "a") as log:
        adopt_priority(nice, log, "study", "run", "--runner local")
        return subprocess.run(
            ["bash", "-c", line], stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ, **JOB_ENV)
        ).returncode


def run_ray(
    specs: List[Dict],
    jobs: int = 2,
    only: Optional[List[str]] = None,
    address: Optional[str] = None,
    gpus_per_run: float = 0.0,
) -> Dict[str, int]:
    """Every pending run as a Ray task; returns {run folder: exit code}."""
    import ray

    pending = pending_runs(specs, only)
    if not pending:
        return {}
    started_here = not ray.is_initialized()
    if started_here:
        if address:
            init_ray(ray, address=address, log_to_driver=False)
        else:  # a local instance sized to the jobs; no dashboard on a small machine
            start_local_ray(ray, jobs)
    task = ray.remote(num_cpus=1, num_gpus=gpus_per_run, max_retries=0)(_run_job)
    refs = {}
    nice = os.getpriority(os.PRIO_PROCESS, 0)  # the study's own priority, for its runs (Ray's workers: 15)
    for spec, run in pending:
        refs[task.remote(job_command(spec, run), str(run["dir"]), nice)] = run["dir"]
        print(f"[study] submitted {run['dir']} to Ray", flush=True)
    codes = {}
    try:
        remaining = list(refs)
        while remaining:
            ready, remaining = ray.wait(remaining, num_returns=1)
            folder = refs[ready[0]]
            codes[str(folder)] = code = ray.get(ready[0])
            if code == 0:
                print(f"[study] finished {folder}", flush=True)
            else:
                print(f"[study] FAILED {folder} (exit {code}); see {folder / 'train.log'}", flush=True)
    finally:
        if started_here:
            shutdown_local_ray(ray)
    return codes


RAY_OWNER_ENV = "EFGCL_RAY_OWNER"  # marks every process of a local Ray instance with the instance's owner


def init_ray(ray, **init_kwargs) -> None:
    """ray.init, keeping this process's own SIGINT and SIGTERM handlers: Ray's driver installs a failure
    handler that on SIGTERM prints a stack and aborts (exit 134), so a campaign's finally, which stops its
    jobs and Ray, never ran, and the jobs' graphs outlived it."""
    import signal

    kept = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    ray.init(**init_kwargs)
    for sig, handler in kept.items():
        if handler is not None:  # (None: a handler not installed from Python; nothing to put back)
            signal.signal(sig, handler)


def start_local_ray(ray, num_cpus: int) -> None:
    """A local Ray instance sized to the jobs, no dashboard; its processes (GCS, raylet, the raylet's agents,
    workers) inherit RAY_OWNER_ENV, by which shutdown_local_ray finds them."""
    os.environ[RAY_OWNER_ENV] = f"{os.getpid()}-{time.time_ns()}"
    init_ray(ray, num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)


def shutdown_local_ray(ray) -> None:
    """ray.shutdown of the instance start_local_ray began, then the end of any of its processes still running:
    after a campaign's SIGTERM the raylet's dashboard and runtime-env agents outlived the shutdown (their parent
    gone, a minute later still running; one started after a list of this process's children was taken)."""
    import psutil

    owner = os.environ.get(RAY_OWNER_ENV)
    ray.shutdown()
    left = []
    for proc in psutil.process_iter():
        try:
            if proc.pid != os.getpid() and owner and proc.environ().get(RAY_OWNER_ENV) == owner:
                proc.kill()
                left.append(proc)
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
            continue
    psutil.wait_procs(left, timeout=10)
