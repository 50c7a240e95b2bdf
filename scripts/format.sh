#!/usr/bin/env bash
# Formats every C++ file of the work tree that git does not ignore (tracked or new) with
# .clang-format (Debian 12's clang-format 14).
#   format.sh           rewrites the files in place
#   format.sh --check   changes nothing; lists each file that differs and exits 1 if any does
set -euo pipefail
cd "$(dirname "$0")/.."
files=()
while IFS= read -r f; do
  [ -f "$f" ] && files+=("$f")  # a tracked file deleted in the work tree is not checked
done < <(git ls-files --cached --others --exclude-standard '*.cpp' '*.hpp' '*.h' '*.cc')
if [ "${1:-}" = --check ]; then
  bad=()
  for f in "${files[@]}"; do
    clang-format --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
  done
  if [ ${#bad[@]} -gt 0 ]; then
    echo "format-check: ${#bad[@]} of ${#files[@]} files differ from .clang-format (make format rewrites them):" >&2
    printf '  %s\n' "${bad[@]}" >&2
    exit 1
  fi
  echo "format-check: ${#files[@]} files as .clang-format has them"
else
  clang-format -i "${files[@]}"
  echo "format: ${#files[@]} files formatted"
fi
