#!/bin/sh
# The README's screenshot of the browser thin client (docs/web-client.png), taken as tests/browser
# runs the page: envmapd with its defaults on a private socket, Debian's websockify serving
# client/web and bridging to it on a loopback port, headless Chromium with SwiftShader WebGL.
# --virtual-time-budget lets the page finish hello, get_atlas and its first get_uvs before the shot.
#
#   scripts/web_screenshot.sh [ENVMAPD] [OUT.png]   (defaults: build/daemon/server/envmapd, docs/web-client.png)
set -eu
cd "$(dirname "$0")/.."
envmapd=${1:-build/daemon/server/envmapd}
out=${2:-docs/web-client.png}
tmp=$(mktemp -d /tmp/envmapd-shot.XXXXXX)
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
"$envmapd" --socket "$tmp/envmapd.sock" --backend egl-surfaceless 2>"$tmp/envmapd.log" &
daemon=$!
websockify --web client/web --unix-target "$tmp/envmapd.sock" "127.0.0.1:$port" >"$tmp/websockify.log" 2>&1 &
bridge=$!
trap 'kill $bridge $daemon 2>/dev/null; wait $bridge $daemon 2>/dev/null; rm -rf "$tmp"' EXIT
i=0
until [ -S "$tmp/envmapd.sock" ] && python3 -c "import socket; socket.create_connection(('127.0.0.1', $port), 1)" 2>/dev/null; do
  i=$((i + 1))
  [ $i -lt 100 ] || { echo "envmapd or websockify did not start:" >&2; cat "$tmp"/*.log >&2; exit 1; }
  sleep 0.1
done
chromium --headless=new --use-angle=swiftshader --enable-unsafe-swiftshader --no-sandbox --no-first-run \
  --force-color-profile=srgb --user-data-dir="$tmp/profile" --window-size=800,600 --virtual-time-budget=15000 \
  --screenshot="$PWD/$out" "http://127.0.0.1:$port/index.html" >"$tmp/chromium.log" 2>&1
echo "$out: $(wc -c <"$out") bytes"
