#!/usr/bin/env python3
"""Fails when a test was skipped that tests/ci/allowed_skips.txt does not allow.

Tests skip themselves when what they need is missing (no GL context, no chromium, no
systemd-socket-activate): right on a developer's machine, wrong in CI, where a broken Mesa would
otherwise leave the suite green with no GL coverage at all. scripts/dev test runs ctest with
--output-junit and then this script; ENVMAP_ALLOW_SKIPS=1 turns the failure into a warning, for a
machine known to lack something.

usage: check_skips.py <ctest junit xml> <allowed_skips.txt>
"""
import os
import sys
import xml.etree.ElementTree as ET


def skipped_tests(junit_path):
    names = []
    for case in ET.parse(junit_path).getroot().iter("testcase"):
        # CTest writes status="skipped" or a <skipped> child, depending on its version.
        if case.get("status") in ("skipped", "notrun", "disabled") or case.find("skipped") is not None:
            names.append(case.get("name"))
    return names


def allowed(path):
    names = set()
    with open(path, encoding="utf-8") as f:
        for line in f:
            name = line.split("#", 1)[0].strip()
            if name:
                names.add(name)
    return names


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    skipped = skipped_tests(sys.argv[1])
    ok = allowed(sys.argv[2])
    unexpected = [n for n in skipped if n not in ok]
    print(f"check_skips: {len(skipped)} skipped, {len(skipped) - len(unexpected)} of them allowed")
    if not unexpected:
        return 0
    for n in unexpected:
        print(f"check_skips: skipped and not allowed: {n}", file=sys.stderr)
    if os.environ.get("ENVMAP_ALLOW_SKIPS") == "1":
        print("check_skips: ENVMAP_ALLOW_SKIPS=1, so this is only a warning", file=sys.stderr)
        return 0
    print("check_skips: a test skipped for something missing (see its output in ctest's log); fix the "
          "machine, or set ENVMAP_ALLOW_SKIPS=1 to accept it", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
