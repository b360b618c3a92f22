#!/usr/bin/env python3
"""Compares two CSV files of akf-ilc-sim cell by cell (read as RFC 4180 CSV): text cells exactly, numbers to a relative
1e-9 (what a different libm may change in the last bits, far below any change of behaviour).
Prints the first differences and exits 1 if there are any.
    compare_csv.py EXPECTED ACTUAL"""
import csv
import math
import sys


def same(a: str, b: str) -> bool:
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    if math.isnan(x) and math.isnan(y):
        return True
    return math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-15)


def main() -> int:
    expected_path, actual_path = sys.argv[1], sys.argv[2]
    with open(expected_path, newline="", encoding="utf-8") as f:
        expected = list(csv.reader(f))
    with open(actual_path, newline="", encoding="utf-8") as f:
        actual = list(csv.reader(f))
    problems = []
    if len(expected) != len(actual):
        problems.append(f"{len(actual)} lines, expected {len(expected)}")
    for n, (ec, ac) in enumerate(zip(expected, actual), start=1):
        if len(ec) != len(ac) or not all(same(x, y) for x, y in zip(ec, ac)):
            problems.append(f"row {n}:\n  expected {ec}\n  actual   {ac}")
        if len(problems) >= 5:
            break
    if problems:
        print(f"{actual_path} differs from {expected_path}:")
        print("\n".join(problems))
        return 1
    print(f"{actual_path}: {len(actual)} lines as expected")
    return 0


if __name__ == "__main__":
    sys.exit(main())
