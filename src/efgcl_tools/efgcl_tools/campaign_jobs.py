"""Who runs a --jobs campaign's jobs: child processes here, or Ray tasks (``campaign --runner ray``).

A job is one campaign process (``python -m efgcl_tools.campaign ... --trial-indices``) with its own graph on its
own ROS domain and its own output folder; the parent merges their summaries as they come. Both runners take the
same commands and environments and keep the same promise: every job, and every process a job started, is
stopped on every path out.

- ``ProcessJobs``: each job a child process of this one (processes.start: a session of its own).
- ``RayJobs``: each job a Ray task asking for ``cpus_per_job`` CPUs, on a local Ray instance sized to the jobs or
  an existing cluster (``--address``). The task starts the job's process where Ray placed it and stops it when
  the task is cancelled (a stop here, an error in another job), so no graph outlives the campaign. On a local
  instance the campaign does not leave that to the cancellation: each task writes its job's PID beside the job's
  log, and a stop ends those jobs itself before it cancels the tasks and shuts Ray down (in CI a job outlived the
  campaign: the cancelled task's get returned, the instance's shutdown killed its worker, and the worker had not
  yet stopped its job). Ray starts
  its workers at nice 15, where beside a busy process a graph gets a few % of a core and a lockstep trial takes
  minutes: the task runs its job at the campaign's own priority where the worker may lower its niceness (root,
  CAP_SYS_NICE), and the job's log says which it got. On a cluster, each node needs this workspace at the same
  path, and the output folder on a file system every node writes (the jobs write their summaries there).
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from typing import Dict, List, Optional

from . import processes


class ProcessJobs:
    """Each job a child process of this one."""

    name = "processes"

    def __init__(self):
        self.children: List[subprocess.Popen] = []
        self.logs = []

    def start(self, cmd: List[str], env: Dict[str, str], log_path: str) -> None:
        log = open(log_path, "w")
        self.logs.append(log)
        self.children.append(processes.start(cmd, stdout=log, stderr=subprocess.STDOUT, env=env))

    def codes(self) -> List[Optional[int]]:
        """Each job's exit code, None while it runs."""
        return [processes.poll(c) for c in self.children]

    def stop(self) -> None:
        processes.stop(self.children, timeout=60)
        for log in self.logs:
            log.close()


def _default_signals() -> None:
    """In the job's process, before its exec: SIGINT and SIGTERM delivered and handled by default again."""
    stops = (signal.SIGINT, signal.SIGTERM)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, stops)
    for sig in stops:
        signal.signal(sig, signal.SIG_DFL)


def pid_path(log_path: str) -> str:
    """Where run_job writes the PID (and start time) of its job's process: beside the job's log."""
    return log_path + ".pid"


def _job_process(path: str):
    """The job process named in ``path`` (a session leader run_job started on this host), or None: not written
    yet, gone, or its PID reused since."""
    import psutil

    try:
        pid, started = open(path).read().split()
        proc = psutil.Process(int(pid))
        return proc if abs(proc.create_time() - float(started)) < 1e-3 else None
    except (OSError, ValueError, psutil.NoSuchProcess):
        return None


def _stop_job_processes(paths: List[str], timeout: float = 60.0) -> None:
    """SIGINT to each job named in ``paths`` (as processes.stop sends), then SIGKILL to the session of any still
    running past ``timeout`` s."""
    import psutil

    procs = [p for p in map(_job_process, paths) if p is not None]
    for proc in procs:
        try:
            proc.send_signal(signal.SIGINT)
        except psutil.NoSuchProcess:
            pass
    _, alive = psutil.wait_procs(procs, timeout=timeout)
    for proc in alive:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


def run_job(cmd: List[str], env: Dict[str, str], log_path: str, nice: Optional[int] = None) -> int:
    """One job where Ray placed it: its process, at the campaign's priority ``nice`` where allowed; stopped (with
    everything it started) when the task ends for any reason, a cancellation included."""
    from efgcl_train.study_queue import adopt_priority

    with open(log_path, "w") as log:
        adopt_priority(nice, log, "campaign", "job", "--runner processes")
        # a Ray worker blocks SIGINT, and a blocked signal stays blocked across exec: the job's recorders did not
        # stop on it (the trial recorder's stop timed out and no trial was judged)
        child = processes.start(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, preexec_fn=_default_signals)
        try:
            import psutil

            with open(pid_path(log_path), "w") as f:
                f.write(f"{child.pid} {psutil.Process(child.pid).create_time()!r}\n")
            # polled, not waited for: a cancellation reaches the task between two looks (not inside a waitpid)
            while child.poll() is None:
                time.sleep(0.2)
            return child.returncode
        finally:
            processes.stop([child], timeout=60)


class RayJobs:
    """Each job a Ray task."""

    name = "ray"

    def __init__(self, jobs: int, address: Optional[str] = None, cpus_per_job: float = 1.0):
        import ray

        self.ray = ray
        self.started_here = not ray.is_initialized()
        if self.started_here:
            from efgcl_train.study_queue import init_ray, start_local_ray

            if address:
                init_ray(ray, address=address, log_to_driver=False)
            else:  # a local instance sized to the jobs; no dashboard on a small machine
                start_local_ray(ray, max(1, round(jobs * cpus_per_job)))
        self.task = ray.remote(num_cpus=cpus_per_job, max_retries=0)(run_job)
        self.refs = []
        self.log_paths: List[str] = []
        self.local = self.started_here and not address  # the jobs run on this host
        self.nice = os.getpriority(os.PRIO_PROCESS, 0)  # the campaign's own (Ray's workers: 15)

    def start(self, cmd: List[str], env: Dict[str, str], log_path: str) -> None:
        self.refs.append(self.task.remote(cmd, env, log_path, self.nice))
        self.log_paths.append(log_path)

    def codes(self) -> List[Optional[int]]:
        done, _ = self.ray.wait(self.refs, num_returns=len(self.refs), timeout=0)
        out = []
        for ref in self.refs:
            if ref not in done:
                out.append(None)
                continue
            try:
                out.append(self.ray.get(ref))
            except Exception:  # the task itself failed (its worker died): a job that did not finish
                out.append(-1)
        return out

    def stop(self) -> None:
        """Cancel the tasks still running (their jobs are stopped by run_job's own exit), wait for them. On a
        local instance each running job is stopped here first, by the PID its task wrote."""
        pending = [(ref, log) for ref, log, code in zip(self.refs, self.log_paths, self.codes()) if code is None]
        if self.local:
            _stop_job_processes([pid_path(log) for _, log in pending])
        pending = [ref for ref, _ in pending]
        for ref in pending:
            self.ray.cancel(ref)  # a KeyboardInterrupt in the task: run_job's finally stops its process
        for ref in pending:
            try:
                self.ray.get(ref, timeout=90)
            except Exception:  # cancelled, as asked
                pass
        if self.started_here:
            from efgcl_train.study_queue import shutdown_local_ray

            shutdown_local_ray(self.ray)
