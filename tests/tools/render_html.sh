#!/usr/bin/env bash
# Renders an HTML page (kiln view's, the bake report's) in headless Chromium with WebGL on
# SwiftShader (no GPU needed), writes a screenshot and prints the page's console messages.
#   tests/tools/render_html.sh PAGE.html[#hash] OUT.png [WIDTHxHEIGHT]
# stdout: one line per console message (console.log/warn/error and uncaught exceptions all
# arrive as Chromium's "INFO:CONSOLE" lines), e.g. `CONSOLE "Uncaught TypeError: ..."`.
# No host resolves: nothing is fetched from the network. Exit status: Chromium's (0 when
# the screenshot was written). Runs as root: --no-sandbox.
set -uo pipefail
page=$1 out=$2 size=${3:-640x480}
chromium=${KILN_CHROMIUM:-chromium}
case $page in
  /*) url="file://$page" ;;
  *) url="file://$PWD/$page" ;;
esac
log=$(mktemp)
profile=$(mktemp -d)
trap 'rm -rf "$log" "$profile"' EXIT
timeout 120 "$chromium" --headless=new --no-sandbox --disable-gpu --use-gl=angle --use-angle=swiftshader \
  --enable-unsafe-swiftshader --user-data-dir="$profile" --no-first-run --disable-extensions \
  --host-resolver-rules="MAP * ~NOTFOUND, EXCLUDE localhost" \
  --window-size="${size/x/,}" --virtual-time-budget=5000 --screenshot="$out" \
  --enable-logging=stderr --v=0 "$url" >/dev/null 2>"$log"
status=$?
sed -n 's/^\[[^]]*:CONSOLE[^]]*\] /CONSOLE /p' "$log"
[ -s "$out" ] || { echo "render_html: no screenshot; chromium said:" >&2; grep -v dbus "$log" | tail -20 >&2; }
exit $status
