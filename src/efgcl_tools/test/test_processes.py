"""efgcl_tools.processes: what a tool starts can be stopped with SIGINT, even from a tool run as a background job."""

import signal
import subprocess
import sys
import textwrap

import pytest


def test_a_tool_started_with_sigint_ignored_starts_children_that_sigint_stops():
    """A non-interactive shell's `tool &` starts the tool with SIGINT ignored; its children inherited that, so the
    SIGINT of processes.stop was lost on them (a `train` ran on until killed). The tool here is a Python process
    started so; its child, started by processes.start, must have SIGINT not ignored and stop on it."""
    tool = textwrap.dedent(
        """
        import signal, sys
        from efgcl_tools import processes
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN  # as a background job has it
        child = processes.start([sys.executable, "-c", "import time; print('up', flush=True); time.sleep(60)"],
                                stdout=__import__("subprocess").PIPE, text=True)
        child.stdout.readline()
        with open(f"/proc/{child.pid}/status") as status:
            ignored = int(next(l for l in status if l.startswith("SigIgn:")).split()[1], 16)
        print("child ignores SIGINT:", bool(ignored & (1 << (signal.SIGINT - 1))), flush=True)
        child.send_signal(signal.SIGINT)
        print("child exit:", child.wait(10), flush=True)
        """
    )

    def ignore_sigint():
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    run = subprocess.run([sys.executable, "-c", tool], preexec_fn=ignore_sigint, capture_output=True, text=True,
                         timeout=60)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    assert "child ignores SIGINT: False" in run.stdout, run.stdout
    assert "child exit: 1" in run.stdout or "child exit: -2" in run.stdout, run.stdout  # KeyboardInterrupt or SIGINT


@pytest.mark.parametrize("sig, exit_line", [(signal.SIGTERM, "SystemExit 143"), (signal.SIGINT, "KeyboardInterrupt")])
def test_a_stop_signal_inside_a_poll_of_a_child_is_raised_after_the_poll(sig, exit_line):
    """A handler that raised inside Popen.poll, between its taking the wait lock and the try that gives it back, left
    the lock held: the campaign's stop then waited for ever on its policy node (a zombie). The tool's stop signals
    are held while processes.poll runs: here the signal lands inside the poll, and the exit comes after it."""
    tool = textwrap.dedent(
        f"""
        import os, sys
        from efgcl_tools import processes
        processes.exit_on_sigterm()
        child = processes.start([sys.executable, "-c", "import time; time.sleep(60)"])
        real_poll, events = child.poll, []

        def poll_that_a_signal_lands_in():
            os.kill(os.getpid(), {int(sig)})  # its handler runs at one of the next bytecodes: inside this poll
            for _ in range(10000):
                pass
            events.append("poll finished")
            return real_poll()

        child.poll = poll_that_a_signal_lands_in
        try:
            processes.poll(child)
        except SystemExit as exc:
            events.append(f"SystemExit {{exc.code}}")
        except KeyboardInterrupt:
            events.append("KeyboardInterrupt")
        child.poll = real_poll
        print(events, flush=True)
        processes.stop([child], timeout=10)
        print("child stopped:", child.returncode is not None, flush=True)
        """
    )
    run = subprocess.run([sys.executable, "-c", tool], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr[-2000:]
    assert f"['poll finished', '{exit_line}']" in run.stdout, run.stdout
    assert "child stopped: True" in run.stdout, run.stdout
