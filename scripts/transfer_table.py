"""Print the transfer table of results/transfer.md from campaign summaries.

python scripts/transfer_table.py results/campaign/*/summary.json
"""

import json
import sys
from pathlib import Path


def main(paths) -> int:
    print(
        "| task | driver | PD rate | gaps | trials | successes | rate | 95 % Wilson | re-run for recording "
        "| failures (kind: count) | wall |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for path in paths:
        d = json.loads(Path(path).read_text())
        kinds = {}
        for r in d["records"]:
            if r["success"]:
                continue
            m = r["metrics"]
            if "error" in m:
                kind = "did not complete" if "did not complete" in m["error"] else "recording"
            elif "judgement_error" in m:
                kind = "recording"
            elif m.get("ballistic_time_s", 1.0) < 0.05:
                kind = "no take-off"
            else:
                kind = "landing/rotation"
            kinds[kind] = kinds.get(kind, 0) + 1
        reruns = sum(r.get("attempts", 1) - 1 for r in d["records"])
        lo, hi = d["ci95"]
        gaps = Path(d["gaps"]).stem + "".join(f" + `{item}`" for item in d.get("gap_set", []))
        print(
            f"| {d['task']} | {d.get('driver', 'mujoco')} | {d.get('pd_rate_hz', 1000.0):g} Hz | {gaps} | {d['trials']} | {d['successes']} | {d['success_rate']:.0%} | "
            f"{lo:.0%}-{hi:.0%} | {reruns} | {', '.join(f'{k}: {v}' for k, v in sorted(kinds.items())) or '-'} | "
            f"{d['wall_s']:.0f} s |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
