#!/usr/bin/env python3
"""scripts/debian_mirror.py on sample apt directories: the one-line format (sources.list, *.list, with
options and comments), deb822 (*.sources: several types, folded fields, comments inside a stanza,
disabled stanzas), other archives listed first, unusable URI schemes, and no source at all (exit 1
with a message naming the override). Exits 1 listing every case that came out wrong.
"""
import pathlib
import subprocess
import sys
import tempfile

SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "debian_mirror.py"

ONE_LINE = {
    "sources.list": """# one-line format
deb-src http://source-only.example/debian bookworm main
deb [arch=amd64 signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] http://one.example/debian/ bookworm main contrib
deb [ arch=amd64 ] http://one.example/debian bookworm-updates main
deb http://one-security.example/debian-security bookworm-security main  # security
""",
    "sources.list.d/cloud.list": "deb https://packages.cloud.google.com/apt cloud-sdk-bookworm main\n",
    "sources.list.d/ignored.list.disabled": "deb http://ignored.example/debian trixie main\n",
}

DEB822 = {
    "sources.list.d/aaa-nodesource.sources": """Types: deb
URIs: https://deb.nodesource.com/node_20.x
Suites: nodistro
Components: main
""",
    "sources.list.d/debian.sources": """Types: deb-src
URIs: http://source-only.example/debian
Suites: bookworm
Components: main

Types: deb
URIs: http://disabled.example/debian
Suites: bookworm
Components: main
Enabled: no

Types: deb deb-src
# a comment inside the stanza
URIs: cdrom:[Debian]/ http://deb822.example/debian
Suites: bookworm
 bookworm-updates
Components: main

Types: deb
URIs: http://deb822-security.example/debian-security
Suites: bookworm-security
Components: main
""",
}

# (files, suite, expected URI or None for "exit 1")
CASES = [
    (ONE_LINE, "bookworm", "http://one.example/debian"),
    (ONE_LINE, "bookworm-updates", "http://one.example/debian"),
    (ONE_LINE, "bookworm-security", "http://one-security.example/debian-security"),
    (ONE_LINE, "trixie", None),
    (DEB822, "bookworm", "http://deb822.example/debian"),
    (DEB822, "bookworm-updates", "http://deb822.example/debian"),
    (DEB822, "bookworm-security", "http://deb822-security.example/debian-security"),
    (DEB822, "nodistro", "https://deb.nodesource.com/node_20.x"),
    ({**DEB822, "sources.list": "deb http://first.example/debian bookworm main\n"}, "bookworm", "http://first.example/debian"),
    ({}, "bookworm", None),
]


def run(files, suite):
    with tempfile.TemporaryDirectory() as d:
        for name, text in files.items():
            path = pathlib.Path(d, name)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
        return subprocess.run([sys.executable, str(SCRIPT), suite, "--apt-dir", d], capture_output=True, text=True)


def main():
    wrong = []
    for files, suite, expected in CASES:
        r = run(files, suite)
        if expected is None:
            if r.returncode != 1 or r.stdout or "ENVMAP_DEBIAN_MIRROR" not in r.stderr:
                wrong.append(f"{sorted(files)} {suite}: expected exit 1 naming ENVMAP_DEBIAN_MIRROR, got {r.returncode} {r.stdout!r} {r.stderr!r}")
        elif r.returncode != 0 or r.stdout.strip() != expected:
            wrong.append(f"{sorted(files)} {suite}: expected {expected}, got {r.returncode} {r.stdout!r} {r.stderr!r}")
    for line in wrong:
        print(line, file=sys.stderr)
    print(f"debian_mirror: {len(CASES)} cases, {len(wrong)} wrong")
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main())
