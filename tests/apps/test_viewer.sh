#!/usr/bin/env bash
# omnidp view in headless Chromium against a dataset made here (tests/web/viewer_test.mjs says
# what is checked and measured).
set -uo pipefail
omnidp=$1
web=$2
export HDF5_PLUGIN_PATH=$3  # h5py edits a zstd episode
tmp=${OMNIDP_KEEP:-$(mktemp -d)}
[ -n "${OMNIDP_KEEP:-}" ] || trap 'rm -rf "$tmp"' EXIT
node "$web/viewer_test.mjs" "$omnidp" "$tmp"
