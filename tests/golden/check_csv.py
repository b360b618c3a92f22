#!/usr/bin/env python3
"""Reads every CSV file under the given folders with Python's csv module (what pandas, a
spreadsheet or any RFC 4180 reader sees) and checks that each row has as many cells as the
header, that every file has rows, and that the cells of known columns hold what they should
(a label shifted into a number column, or the reverse, fails). Exits 1 on the first problems.
    check_csv.py DIR [DIR ...]"""
import csv
import math
import pathlib
import re
import sys

# Columns that hold labels; every other column of these files holds a number or is empty.
TEXT_COLUMNS = {"method", "axis", "predictor", "parameter", "decision"}
PREDICTOR = re.compile(r"^(none|nominal|oracle|hold|trend|auto\(.*\))$")


def number(cell: str) -> bool:
    if cell == "":
        return True
    try:
        float(cell)
    except ValueError:
        return False
    return True


def check(path: pathlib.Path, problems: list) -> int:
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        problems.append(f"{path}: no rows under the header")
        return 0
    header = rows[0]
    for n, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            problems.append(f"{path}:{n}: {len(row)} cells, the header has {len(header)}: {row}")
            continue
        for name, cell in zip(header, row):
            if name == "predictor" and not PREDICTOR.match(cell):
                problems.append(f"{path}:{n}: predictor '{cell}' is not a predictor label")
            elif name not in TEXT_COLUMNS and not number(cell):
                problems.append(f"{path}:{n}: column {name} holds '{cell}', not a number")
        if len(problems) >= 10:
            break
    return len(rows) - 1


def main() -> int:
    problems: list = []
    files = sorted(p for d in sys.argv[1:] for p in pathlib.Path(d).rglob("*.csv"))
    if not files:
        print("check_csv.py: no CSV files in " + " ".join(sys.argv[1:]))
        return 1
    for path in files:
        rows = check(path, problems)
        print(f"{path}: {rows} rows")
    if problems:
        print("\n".join(problems[:10]))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
