#!/usr/bin/env python3
"""Fails when a test was skipped that tests/ci/allowed_skips.txt does not allow.

Tests skip themselves when what they need is missing (no GL context, no chromium, no
systemd-socket-activate): right on a developer's machine, wrong in CI, where a broken Mesa would
otherwise leave the suite green with no GL coverage at all. Each runner reports its skips in a
JUnit-style XML file, and this script reads them all:

  * ctest --output-junit: one <testcase> per ctest entry (a GoogleTest case, or a whole script such
    as browser_thin_client that exits with its SKIP_RETURN_CODE), named as ctest names it;
  * pytest --junitxml (the pytest entries of ctest write one each: their skips happen inside one ctest
    entry that passes, so ctest's file cannot show them), a case named "<module>.<test>" or
    "<module>.<Class>.<test>" ("test_daemon.test_render[png]");
  * a GoogleTest binary's --gtest_output=xml (scripts/dev's tsan-threads step runs binaries without
    ctest), a case named "<Suite>.<Test>" as ctest names it.

A file that names no test case at all fails too: a runner that wrote nothing proves nothing.
ENVMAP_ALLOW_SKIPS=1 turns the failure into a warning, for a machine known to lack something.

usage: check_skips.py <allowed_skips.txt> <junit xml>...
"""
import os
import sys
import xml.etree.ElementTree as ET


def case_name(case):
    """The name allowed_skips.txt uses for a <testcase>: ctest writes classname == name; pytest and
    GoogleTest write the module or suite as classname."""
    name = case.get("name") or ""
    classname = case.get("classname") or ""
    if classname and classname != name:
        return f"{classname}.{name}"
    return name


def is_skipped(case):
    # ctest: status="notrun" (SKIP_RETURN_CODE, a missing executable) or "disabled", and a <skipped>
    # child; pytest: a <skipped> child; GoogleTest: result="skipped" and a <skipped> child.
    return (case.get("status") in ("skipped", "notrun", "disabled") or case.get("result") == "skipped"
            or case.find("skipped") is not None)


def cases(junit_path):
    """[(name, skipped)] for every <testcase> of one file."""
    return [(case_name(c), is_skipped(c)) for c in ET.parse(junit_path).getroot().iter("testcase")]


def allowed(path):
    names = set()
    with open(path, encoding="utf-8") as f:
        for line in f:
            name = line.split("#", 1)[0].strip()
            if name:
                names.add(name)
    return names


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    ok = allowed(argv[1])
    total, skipped, empty = 0, [], []
    for path in argv[2:]:
        found = cases(path)
        if not found:
            empty.append(path)
        total += len(found)
        skipped += [(path, name) for name, was_skipped in found if was_skipped]
    unexpected = [(p, n) for p, n in skipped if n not in ok]
    print(f"check_skips: {total} tests in {len(argv) - 2} files, {len(skipped)} skipped, "
          f"{len(skipped) - len(unexpected)} of them allowed")
    for p in empty:
        print(f"check_skips: no test case in {p}", file=sys.stderr)
    if not unexpected and not empty:
        return 0
    for p, n in unexpected:
        print(f"check_skips: skipped and not allowed: {n} ({os.path.basename(p)})", file=sys.stderr)
    if unexpected and os.environ.get("ENVMAP_ALLOW_SKIPS") == "1" and not empty:
        print("check_skips: ENVMAP_ALLOW_SKIPS=1, so this is only a warning", file=sys.stderr)
        return 0
    if unexpected:
        print("check_skips: a test skipped for something missing (see its output in the log); fix the "
              "machine, or set ENVMAP_ALLOW_SKIPS=1 to accept it", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
