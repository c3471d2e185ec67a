"""The onboard estimate against ground truth over campaign summaries (campaign --sensors-between-ticks): the
verdicts' agreement and the p95 of the estimate's errors, per campaign, as a markdown table.

    python scripts/estimator_table.py 'results/campaign/estimator/*/summary.json'
"""

import glob
import json
import sys
from pathlib import Path

import numpy as np

KEYS = (
    ("apex_m", "Jump apex (m)"),
    ("rotation_rad", "flip rotation (rad)"),
    ("landing_height_error_m", "landing height (m)"),
    ("tilt_at_end_rad", "final tilt (rad)"),
)


def main(pattern: str) -> int:
    print(
        "| campaign | trials | successes GT / estimate | verdicts agree | "
        + " | ".join(f"p95 error: {t}" for _, t in KEYS)
        + " |"
    )
    print("|---|---|---|---|" + "---|" * len(KEYS))
    for path in sorted(glob.glob(pattern)):
        s = json.loads(Path(path).read_text())
        errors = [r.get("estimate_errors", {}) for r in s["records"]]
        cells = []
        for key, _ in KEYS:
            values = [abs(e[key]) for e in errors if key in e]
            cells.append(f"{np.percentile(values, 95):.4f}" if values else "-")
        compared = s.get("verdicts_compared", 0)
        agree = compared - s.get("verdicts_disagree", 0)
        print(
            f"| {Path(path).parent.name} | {s['trials']} | {s['successes']} / {s.get('estimate_successes', '-')} | "
            f"{agree}/{compared} | " + " | ".join(cells) + " |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1] if len(sys.argv) > 1 else "results/campaign/estimator/*/summary.json"))
