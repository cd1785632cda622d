#!/usr/bin/env python3
"""Writes docs/fmus/<identifier>.md, the port and parameter table of each FMU, from its model.yaml.

usage: document.py FOLDER... --out DIR
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from generate import markdown_table  # noqa: E402
from model_table import TableError, load_table  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", type=Path, nargs="+")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for folder in args.folders:
        try:
            table = load_table(folder.resolve())
        except TableError as exc:
            print(f"document: {exc}", file=sys.stderr)
            return 1
        (args.out / f"{table.identifier}.md").write_text(markdown_table(table))
    return 0


if __name__ == "__main__":
    sys.exit(main())
