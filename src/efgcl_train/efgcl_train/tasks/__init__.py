"""Task registry: one task a file on the shared env."""

from . import backflip, jump, lateral_flip

TASKS = {"jump": jump.make, "backflip": backflip.make, "lateral_flip": lateral_flip.make}


def make_task(name: str):
    try:
        return TASKS[name]()
    except KeyError:
        raise ValueError(f"unknown task {name!r}; known: {sorted(TASKS)}") from None
