#!/usr/bin/python3
"""Fails when ctest's JUnit report (ctest --output-junit) has a skipped or disabled test
that the list of intended skips does not name, or has no test at all: a green `make test`
then means every test it names ran. Usage: check_skips.py CTEST_XML INTENDED_SKIPS"""
import sys
import xml.etree.ElementTree as ET


def main(report: str, intended: str) -> int:
    allowed = set()
    for line in open(intended):
        name = line.split("#", 1)[0].strip()
        if name:
            allowed.add(name)
    cases = ET.parse(report).getroot().iter("testcase")
    ran, skipped = 0, []
    for case in cases:
        status = case.get("status", "run")
        if case.find("skipped") is not None or status in ("notrun", "disabled"):
            skipped.append(case.get("name"))
        else:
            ran += 1
    unexpected = sorted(set(skipped) - allowed)
    if ran == 0:
        print("check_skips: no test ran", file=sys.stderr)
        return 1
    if unexpected:
        print(f"check_skips: {len(unexpected)} tests skipped that {intended} does not list:", file=sys.stderr)
        for name in unexpected:
            print(f"  {name}", file=sys.stderr)
        return 1
    print(f"check_skips: {ran} tests ran; {len(skipped)} skipped, each listed in {intended}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
