"""Task registry: one task a file on the shared env."""
from . import jump

TASKS = {"jump": jump.make}


def make_task(name: str):
    try:
        return TASKS[name]()
    except KeyError:
        raise ValueError(f"unknown task {name!r}; known: {sorted(TASKS)}") from None
