#!/usr/bin/env bash
# The WebXR page's real code in headless Chromium with iwer emulating a Quest 3, against a real
# omnidp teleop (tests/web/webxr_page_test.mjs says what is checked).
set -uo pipefail
omnidp=$1
web=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
node "$web/webxr_page_test.mjs" "$omnidp" "$tmp"
