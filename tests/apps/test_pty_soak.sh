#!/usr/bin/env bash
# teleop --record and record on pseudo-terminals for OMNIDP_SOAK_S seconds under full simulator
# traffic, with a watchdog on their status lines and teleop's control loop. Default 120 s; 30 s in
# a sanitizer build (OMNIDP_SANITIZED): there it looks for memory errors on the same paths, and the
# minutes at real time are the normal build's run.
set -uo pipefail
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
default_s=120
[ -n "${OMNIDP_SANITIZED:-}" ] && default_s=30
/usr/bin/python3 "$(dirname "$0")/pty_soak.py" "$1" "${OMNIDP_SOAK_S:-$default_s}" "$tmp" "$2"
