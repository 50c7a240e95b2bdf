#!/usr/bin/env bash
# teleop --record and record on pseudo-terminals for OMNIDP_SOAK_S seconds (default 120) under
# full simulator traffic, with a watchdog on their status lines and teleop's control loop.
set -uo pipefail
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 "$(dirname "$0")/pty_soak.py" "$1" "${OMNIDP_SOAK_S:-120}" "$tmp" "$2"
