"""Compare two campaign summaries trial by trial: the same gaps, verdicts and metrics?

python scripts/same_trials.py OLD/summary.json NEW/summary.json
"""

import json
import sys

import numpy as np


def main(old_path: str, new_path: str) -> int:
    old, new = (json.load(open(p)) for p in (old_path, new_path))
    worst_gap = worst_metric = 0.0
    verdicts = 0
    for a, b in zip(old["records"], new["records"]):
        for key, value in a["gap"].items():
            worst_gap = max(worst_gap, float(np.max(np.abs(np.asarray(value) - np.asarray(b["gap"][key])))))
        verdicts += a["success"] == b["success"]
        for key, value in a["metrics"].items():
            if isinstance(value, float) and isinstance(b["metrics"].get(key), float):
                worst_metric = max(worst_metric, abs(value - b["metrics"][key]))
    print(f"trials {len(old['records'])} / {len(new['records'])}; same verdict: {verdicts}")
    print(
        f"successes {old['successes']} / {new['successes']}; failed trials {[r['trial'] for r in old['records'] if not r['success']]} / {[r['trial'] for r in new['records'] if not r['success']]}"
    )
    print(f"largest difference: gap values {worst_gap:.3g}, metrics {worst_metric:.3g}")
    print(f"RESULT same_verdicts={verdicts}")
    print(f"RESULT max_metric_difference={worst_metric:.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(*sys.argv[1:3]))
