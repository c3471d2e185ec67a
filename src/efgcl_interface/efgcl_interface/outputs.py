"""Outputs that a tool must not destroy: one check for every tool that writes a student, a bag or a report.

A tool refuses, before it starts any work, to write over one of its own inputs (whatever ``--force`` says),
and over an existing file unless told to (``--force`` / ``overwrite:=true``). The message is one line
naming the file and what to do.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Union

PathLike = Union[str, Path]


class OutputRefused(ValueError):
    """Writing this output would destroy a file; the message says which and why."""


def check_output(out: PathLike, inputs: Iterable[PathLike] = (), force: bool = False, flag: str = "--force") -> Path:
    """``out``, if writing it destroys nothing: not one of ``inputs``, and new unless ``force``."""
    out = Path(out)
    for i in inputs:
        if Path(i).exists() and out.exists() and out.resolve() == Path(i).resolve():
            raise OutputRefused(f"{out} is also the input: refusing to write over it (choose another output)")
    if out.exists() and not force:
        raise OutputRefused(f"{out} exists: refusing to replace it ({flag} replaces it)")
    if out.exists() and out.is_dir():
        raise OutputRefused(f"{out} is a folder, not a file")
    return out


def check_output_dir(out: PathLike, force: bool = False, flag: str = "--force") -> Path:
    """A folder a tool fills with its results (a campaign's summary, report and bags): new or empty, or one
    ``force`` lets it replace."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputRefused(f"{out} is a file, not a folder")
    if out.exists() and any(out.iterdir()) and not force:
        raise OutputRefused(f"{out} holds earlier results: refusing to replace them ({flag} replaces them)")
    return out
