#!/usr/bin/env bash
# What the operator sees: the page's cloud, robot and HUD in headless Chromium (monitor view and an
# iwer-emulated Quest 3's XR session), against a real omnidp teleop (tests/web/webxr_view_test.mjs
# says what is checked and measured).
set -uo pipefail
omnidp=$1
web=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
node "$web/webxr_view_test.mjs" "$omnidp" "$tmp"
