#!/usr/bin/env bash
# Independent peer: h5dump decodes a compressed point cloud through our plugin.
# usage: check_with_h5dump.sh EPISODE_FIXTURE_BIN PLUGIN_DIR
set -euo pipefail
fixture=$1
plugin_dir=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
file=$("$fixture" write "$tmp" 5)

# Frame 3, point 100, x y z.
out=$(HDF5_PLUGIN_PATH="$plugin_dir" h5dump -d /observations/point_cloud -s "3,100,0" -c "1,1,3" "$file")
values=$(echo "$out" | sed -n 's/^ *([0-9, ]*): *//p' | tr -d ',' | tr -s ' ')
echo "h5dump: $values"
read -r x y z <<<"$values"
for axis in 0 1 2; do
  got=$(echo "$x $y $z" | cut -d' ' -f$((axis + 1)))
  awk -v got="$got" -v a="$axis" 'BEGIN {
    want = (((3 * 131 + 100 * 17 + a * 7) % 2001) - 1000) / 1000.0 * 0.7;
    d = got - want; if (d < 0) d = -d;
    if (d > 1e-6) { printf "axis %d: h5dump %s, expected %.7f\n", a, got, want; exit 1 }
  }'
done

# Without the plugin the same read must not produce the values (the data really is compressed).
HDF5_PLUGIN_PATH="$tmp" h5dump -d /observations/point_cloud -s "3,100,0" -c "1,1,3" "$file" \
  >"$tmp/noplugin.txt" 2>&1 || true
if grep -q "(3,100,0):" "$tmp/noplugin.txt"; then
  echo "h5dump decoded the point cloud without the plugin?"
  exit 1
fi
echo "h5dump peer: values equal what was written"
