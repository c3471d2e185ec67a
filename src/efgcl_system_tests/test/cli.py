"""Our command-line tools, run the two ways the tiers need (test support, not product code).

``process``: the real executable from the install space, as a user runs it (the full suite; marked ``cli``, since
each start imports torch and costs seconds). ``in_process``: the same console-script entry point (src/PKG/setup.py)
called in this interpreter with the same argv, environment and working folder, its exit code and its stdout and
stderr captured (the unit tier). A refusal test takes the ``cli_mode`` fixture and runs both ways; what it checks
(exit 2, one line, no traceback, no file touched) is the same.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import os
import re
import subprocess
import sys
import traceback
from pathlib import Path

import pytest
from efgcl_testing.ros_harness import executable

ROOT = Path(__file__).resolve().parents[3]
MODES = [pytest.param("in_process", id="in-process"), pytest.param("process", id="process", marks=pytest.mark.cli)]


def entry_point(package: str, name: str):
    """The function ``name`` runs: its console_scripts line in src/PACKAGE/setup.py (``name = module:function``)."""
    text = (ROOT / "src" / package / "setup.py").read_text()
    match = re.search(rf'"{re.escape(name)}\s*=\s*([\w.]+):(\w+)"', text)
    if match is None:
        raise LookupError(f"{package} has no console script {name!r}")
    return getattr(importlib.import_module(match.group(1)), match.group(2))


def run_cli(mode: str, package: str, name: str, *args, env=None, cwd=None, timeout=120):
    """``name``'s exit code, stdout and stderr (a CompletedProcess) run with ``args`` the given way; ``env``: the
    variables to set on top of this process's."""
    argv = [str(a) for a in args]
    if mode == "process":
        return subprocess.run(
            [executable(package, name), *argv],
            capture_output=True,
            text=True,
            cwd=cwd,
            timeout=timeout,
            env=None if env is None else {**os.environ, **env},
        )
    assert mode == "in_process", mode
    main = entry_point(package, name)
    out, err = io.StringIO(), io.StringIO()
    saved_argv, saved_env, saved_cwd = sys.argv, dict(os.environ), os.getcwd()
    code = 0
    try:
        sys.argv = [name, *argv]
        os.environ.update(env or {})
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                result = main()
                code = result if isinstance(result, int) else 0
            except SystemExit as exc:  # what the interpreter would make of it
                if exc.code is None or isinstance(exc.code, int):
                    code = exc.code or 0
                else:
                    print(exc.code, file=sys.stderr)
                    code = 1
            except Exception:  # an uncaught error: the traceback a user would see, exit 1
                traceback.print_exc()
                code = 1
    finally:
        sys.argv = saved_argv
        os.environ.clear()
        os.environ.update(saved_env)
        os.chdir(saved_cwd)
    return subprocess.CompletedProcess([name, *argv], code, out.getvalue(), err.getvalue())
