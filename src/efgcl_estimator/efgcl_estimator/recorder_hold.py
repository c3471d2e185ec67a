"""Estimates held back, in order, until the run's recorder can receive them (plain Python, no ROS).

A recorder that subscribes appears in the graph before the estimator's writers have matched its readers, and
DDS delivers nothing a writer sent before it matched a reader. On a loaded machine that lost a campaign's
first trial the first second of its estimates (results/estimator.md). The recorder's side cannot see it: its
readers match the moment they subscribe. So the writer waits: while a hold is armed, each message is kept
with its publisher, and all of them go out, in the order made, once ``poll(ready)`` finds that ``ready()`` says the recorder reads every
estimate topic and every reader is matched, or ``wait_s`` of wall clock after the hold was armed (said).
"""

from __future__ import annotations

import time
from typing import Any, Callable, List, Optional, Tuple


class RecorderHold:
    def __init__(self, wait: bool, recorder: str, wait_s: float, clock: Callable[[], float] = time.monotonic):
        self.wait_s, self.clock = wait_s, clock
        self.held: List[Tuple[Any, Any]] = []  # (publisher, message) in the order made
        self.arm(wait, recorder)

    def arm(self, wait: bool, recorder: str) -> None:
        """Hold from now until ``recorder`` is ready (``wait`` off or no recorder named: nothing is held; what
        an earlier hold kept is sent at the next ``poll``, which the node calls before each estimate's sends)."""
        self.recorder = recorder
        self.holding = bool(wait and recorder)
        self.since = self.clock()

    def send(self, publisher, message) -> None:
        """Publish ``message`` now, or keep it while the hold lasts."""
        if self.holding:
            self.held.append((publisher, message))
        else:
            publisher.publish(message)

    def poll(self, ready: Callable[[], bool]) -> Optional[str]:
        """End the hold if the recorder is ready or its time is up, sending what was kept; a line saying so."""
        if not self.holding:  # the estimator's every estimate: nothing to do unless a hold was just turned off
            return self._release(None) if self.held else None
        waited = self.clock() - self.since
        if ready():
            return self._release(f"'{self.recorder}' reads the estimates after {waited:.2f} s")
        if waited > self.wait_s:
            return self._release(
                f"'{self.recorder}' did not read every estimate topic within {self.wait_s:g} s; sending without it"
            )
        return None

    def _release(self, why: Optional[str]) -> Optional[str]:
        self.holding = False
        kept, self.held = self.held, []
        for publisher, message in kept:
            publisher.publish(message)
        return f"{why or 'hold ended'}: {len(kept)} held messages sent"
