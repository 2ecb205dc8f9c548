#!/usr/bin/env python3
"""The dependency rule of README.md ("Layout") and docs/DESIGN.md §3, checked on the sources.

Every module may include the public headers (#include "<module>/...") of the modules listed for it
below and of no other; a module's own headers are always allowed. The table is the rule: change it
here, in the README and in docs/DESIGN.md together. Exits 1 listing every include that breaks it.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]

# module -> (source directories, the include prefix its public headers use, modules it may use)
MODULES = {
    # The base layer: Expected/Result, UniqueFd, the log, the event loop, the worker pool, the cancel token.
    "common": (["common"], "common", set()),
    # The child-process spawner that the suites, the benchmarks and the thin-client example start
    # envmapd with: test support, used by no installed program.
    "test_support": (["tests/support/include", "tests/support/src"], "test_support", {"common"}),
    "geometry": (["daemon/geometry"], "geometry", {"common"}),
    "io": (["daemon/io"], "io", {"common", "geometry"}),
    "gl": (["daemon/gl"], "gl", {"common", "io", "geometry"}),
    "protocol": (["protocol"], "protocol", {"common"}),
    "kiosk": (["daemon/kiosk"], "kiosk", {"common", "geometry"}),
    "server": (["daemon/server"], "server", {"common", "protocol", "gl", "io", "geometry", "kiosk"}),
    "tools": (["daemon/tools"], None, {"common", "gl", "io", "geometry"}),
    "client": (["client/src", "client/include"], "envmapd", {"common", "protocol"}),
    # envmapctl reads OBJ files with geometry's loader and image headers (HDR sizes) with io's, to
    # upload them; nothing else of the daemon.
    "envmapctl": (["client/envmapctl"], None, {"common", "envmapd", "protocol", "io", "geometry"}),
    # The thin-client example draws with the daemon's GL context code: it needs a window-less context.
    # It starts its own daemon with --spawn (test support's spawner), as its ctest does.
    "examples": (["client/examples"], None, {"common", "envmapd", "protocol", "gl", "io", "geometry", "test_support"}),
}
PREFIXES = {prefix: name for name, (_, prefix, _) in MODULES.items() if prefix}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/', re.M)


def main():
    broken = []
    for name, (dirs, own, allowed) in MODULES.items():
        allowed_prefixes = {MODULES[m][1] for m in allowed if m in MODULES} | {p for p in allowed if p in PREFIXES}
        for d in dirs:
            for path in sorted((ROOT / d).rglob("*")):
                if path.suffix not in (".h", ".hpp", ".cpp", ".cc"):
                    continue
                for prefix in INCLUDE.findall(path.read_text(encoding="utf-8")):
                    if prefix not in PREFIXES or prefix == own:
                        continue  # a library's own headers, or not a module ("uv_budget.h" and the like)
                    if prefix not in allowed_prefixes:
                        broken.append(f"{path.relative_to(ROOT)}: {name} includes {prefix}/ ({PREFIXES[prefix]})")
    for line in broken:
        print(line, file=sys.stderr)
    print(f"dependency rule: {len(MODULES)} modules, {len(broken)} includes outside the rule")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
