#!/usr/bin/env python3
"""The mirror this machine's apt installs a Debian suite from, read from its own apt sources.

  scripts/debian_mirror.py SUITE [--apt-dir DIR]

Prints the URI of the first enabled `deb` source that lists SUITE exactly (`bookworm`,
`bookworm-security`), as apt reads them: the one-line format of DIR/sources.list and
DIR/sources.list.d/*.list (`deb [options] URI SUITE COMPONENT...`) and the deb822 format of
DIR/sources.list.d/*.sources (Types, URIs, Suites, Enabled stanzas), in that order, files sorted by
name as apt does. DIR is /etc/apt unless given. Exits 1, saying where it looked, when no source
lists SUITE, so the system and cross tests (scripts/system_test.sh, scripts/cross_test.sh) debootstrap
from the mirror the machine already uses, or stop with a clear error; their environment variables
(ENVMAP_DEBIAN_MIRROR, ENVMAP_DEBIAN_SECURITY_MIRROR) override it.
"""
from __future__ import annotations

import argparse
import pathlib
import sys

# URI schemes a debootstrap inside the test roots can use (not cdrom:, file: of the host, or mirror+).
USABLE_SCHEMES = ("http://", "https://", "ftp://")


def one_line_sources(text: str) -> list[tuple[str, list[str]]]:
    """(URI, [suite]) of each `deb` line of a sources.list file."""
    found = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        words = line.split()
        if not words or words[0] != "deb":
            continue
        words = words[1:]
        if words and words[0].startswith("["):  # options: [arch=amd64 signed-by=...]
            while words and not words[0].endswith("]"):
                words = words[1:]
            words = words[1:]
        if len(words) >= 2:
            found.append((words[0], [words[1]]))
    return found


def deb822_sources(text: str) -> list[tuple[str, list[str]]]:
    """(URI, [suite]) for each URI of each enabled stanza of type deb in a .sources file."""
    stanzas: list[dict[str, str]] = [{}]
    key = None
    for raw in text.splitlines():
        if raw.startswith("#"):
            continue
        if not raw.strip():
            if stanzas[-1]:
                stanzas.append({})
            key = None
            continue
        if raw[0] in " \t" and key:  # a folded continuation of the field above
            stanzas[-1][key] += " " + raw.strip()
            continue
        name, sep, value = raw.partition(":")
        if not sep:
            continue
        key = name.strip().lower()
        stanzas[-1][key] = value.strip()
    found = []
    for s in stanzas:
        if "deb" not in s.get("types", "").split():
            continue
        if s.get("enabled", "yes").strip().lower() in ("no", "false", "0"):
            continue
        suites = s.get("suites", "").split()
        found.extend((uri, suites) for uri in s.get("uris", "").split())
    return found


def sources(apt_dir: pathlib.Path) -> list[tuple[str, list[str]]]:
    found = []
    main = apt_dir / "sources.list"
    if main.is_file():
        found += one_line_sources(main.read_text(encoding="utf-8", errors="replace"))
    parts = apt_dir / "sources.list.d"
    if parts.is_dir():
        for path in sorted(parts.iterdir()):
            if path.suffix == ".list":
                found += one_line_sources(path.read_text(encoding="utf-8", errors="replace"))
            elif path.suffix == ".sources":
                found += deb822_sources(path.read_text(encoding="utf-8", errors="replace"))
    return found


def mirror_for(suite: str, apt_dir: pathlib.Path) -> str | None:
    for uri, suites in sources(apt_dir):
        if suite in suites and uri.startswith(USABLE_SCHEMES):
            return uri.rstrip("/")
    return None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("suite", help="the suite to find, e.g. bookworm or bookworm-security")
    parser.add_argument("--apt-dir", default="/etc/apt", type=pathlib.Path, help="apt's directory (default /etc/apt)")
    args = parser.parse_args()
    uri = mirror_for(args.suite, args.apt_dir)
    if uri is None:
        print(f"debian_mirror.py: no enabled 'deb' source for suite {args.suite} over http(s) or ftp in "
              f"{args.apt_dir}/sources.list, {args.apt_dir}/sources.list.d/*.list or *.sources; "
              "set ENVMAP_DEBIAN_MIRROR (and ENVMAP_DEBIAN_SECURITY_MIRROR) to a Debian mirror's URI",
              file=sys.stderr)
        return 1
    print(uri)
    return 0


if __name__ == "__main__":
    sys.exit(main())
