#!/usr/bin/env python3
"""Write the files generated from the nodes' parameter schemas (efgcl_interface.node_params): the shipped
parameter files config/nodes/{policy_node,driver}.yaml and the parameter tables of docs/driver_contract.md.
--check: write nothing; exit 1 naming each file that is not current (src/efgcl_system_tests/test/test_node_params.py does the same)."""

import argparse
import sys
from pathlib import Path

from efgcl_interface.node_params import generated_texts

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only say which files are not current")
    args = parser.parse_args()
    stale = []
    for path, text in generated_texts(lambda p: (ROOT / p).read_text()).items():
        target = ROOT / path
        if target.exists() and target.read_text() == text:
            continue
        stale.append(path)
        if not args.check:
            target.write_text(text)
            print(f"wrote {path}")
    if args.check and stale:
        print("not current (run scripts/generate_params.py): " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
