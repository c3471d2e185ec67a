#!/usr/bin/env python3
"""identify's model-error floors from calibration draws (issue 33): for each term, the largest error of the fitted
value over the draws x 1.5, as a share of the true value (at least 0.5 %; the payload in kg), the rule of
identify.MODEL_ERROR. Reads the folders scripts/identify_recovery.py wrote (DIR/drawK/identified.json) and the
campaign summary that drew the gaps; prints the floors and RESULT lines; with --write, puts them into
efgcl_tools/identify.py as MODEL_ERROR_EXCITED (the floors of recordings with a slow excitation among them).

    scripts/identify_calibrate.py RECOVERY_DIR CAMPAIGN_DIR [--write]
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

SAFETY = 1.5  # the largest error seen x this
MIN_SHARE = 0.005
TERMS = (
    "motor_strength",
    "motor_no_load_speed",
    "mass_scale",
    "total_mass",
    "rotor_inertia_scale",
    "friction_scale",
    "joint_friction_scale",
)
IDENTIFY = Path(__file__).resolve().parents[1] / "src" / "efgcl_tools" / "efgcl_tools" / "identify.py"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("recovery", help="the folder of identify_recovery.py (drawK/identified.json)")
    ap.add_argument("campaign", help="a campaign folder of the same draws (summary.json: the drawn gaps)")
    ap.add_argument("--write", action="store_true", help="write the floors into identify.py's MODEL_ERROR_EXCITED")
    args = ap.parse_args()
    from kleiyn_description import robot

    records = json.loads((Path(args.campaign) / "summary.json").read_text())["records"]
    worst = {t: 0.0 for t in TERMS}
    worst_payload = 0.0
    draws = sorted(Path(args.recovery).glob("draw*/identified.json"))
    if not draws:
        print(f"no drawK/identified.json under {args.recovery}", file=sys.stderr)
        return 2
    for path in draws:
        k = int(path.parent.name[len("draw") :])
        gap = records[k]["gap"]
        found = json.loads(path.read_text())
        values = dict(found["fitted_values"])
        values["total_mass"] = found["total_mass_kg"]["value"]
        truth = dict(gap, total_mass=robot.TOTAL_MASS * gap["mass_scale"] + gap.get("payload_mass", 0.0))
        for t in TERMS:
            error = abs(values[t] / truth[t] - 1.0)
            worst[t] = max(worst[t], error)
            print(f"draw {k} {t}: {values[t]:.4g} for {truth[t]:.4g} ({error:.1%})")
        payload_error = abs(values["payload_mass"] - gap.get("payload_mass", 0.0))
        worst_payload = max(worst_payload, payload_error)
        print(f"draw {k} payload_mass: {values['payload_mass']:.3g} kg for {gap.get('payload_mass', 0.0):.3g}")
    floors = {t: round(max(SAFETY * worst[t], MIN_SHARE), 3) for t in TERMS}
    floors["payload_kg"] = round(SAFETY * worst_payload, 2)
    for t, v in floors.items():
        print(f"RESULT model_error_{t}={v}")
    if args.write:
        text = IDENTIFY.read_text()
        body = "".join(f'    "{t}": {v!r},\n' for t, v in floors.items())
        block = f"MODEL_ERROR_EXCITED = {{  # by scripts/identify_calibrate.py (results/identify.md)\n{body}}}"
        new, n = re.subn(r"^MODEL_ERROR_EXCITED = \{[^}]*\}[^\n]*", lambda _: block, text, count=1, flags=re.M)
        if n != 1:
            print(f"no MODEL_ERROR_EXCITED line in {IDENTIFY}", file=sys.stderr)
            return 1
        IDENTIFY.write_text(new)
        print(f"wrote MODEL_ERROR_EXCITED into {IDENTIFY}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
