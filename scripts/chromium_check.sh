#!/usr/bin/env bash
# Loads a report page in headless Chromium, offline, and checks that its script ran cleanly.
#
# Usage: scripts/chromium_check.sh REPORT.html OUT.png
#
# Fails (exit 1) when the console logs an error or an uncaught exception, or when the page's
# script did not mark the stick figure as drawn (body data-figure="drawn" in the final DOM).
# Writes a 1280x2000 screenshot to OUT.png for a person (or a test) to look at.
set -euo pipefail
page=$(realpath "$1")
shot=$2
browser=${CHROMIUM:-chromium}
profile=$(mktemp -d)
log=$(mktemp)
trap 'rm -rf "$profile" "$log"' EXIT
flags=(--headless --no-sandbox --disable-gpu --disable-background-networking --disable-component-update
       --disable-sync --no-first-run --user-data-dir="$profile" --enable-logging=stderr --v=0
       --virtual-time-budget=3000 --window-size=1280,2000)
dom=$("$browser" "${flags[@]}" --dump-dom "file://$page" 2>"$log")
"$browser" "${flags[@]}" --screenshot="$shot" "file://$page" 2>>"$log" >/dev/null
if grep -E 'CONSOLE.*(Uncaught|Error|error)|:ERROR:CONSOLE' "$log"; then
    echo "chromium_check: console errors in $page" >&2
    exit 1
fi
if ! grep -q 'data-figure="drawn"' <<<"$dom"; then
    echo "chromium_check: the stick figure was not drawn in $page" >&2
    exit 1
fi
[ -s "$shot" ] || { echo "chromium_check: no screenshot written" >&2; exit 1; }
echo "chromium_check: ok, screenshot $shot"
