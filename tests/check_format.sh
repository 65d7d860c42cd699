#!/bin/bash
# Fails if any project C++ file differs from .clang-format's style (generated code is in build
# trees and never checked). Exits 77 (skip) when clang-format is not installed.
set -euo pipefail
ROOT=$1
command -v clang-format >/dev/null || { echo "SKIP: clang-format not installed"; exit 77; }
cd "$ROOT"
mapfile -t files < <(git ls-files -- '*.cpp' '*.hpp' '*.h' '*.cc' 2>/dev/null || true)
if [ ${#files[@]} -eq 0 ]; then
  mapfile -t files < <(find agents core sim tests -name '*.cpp' -o -name '*.hpp')
fi
clang-format --dry-run -Werror "${files[@]}"
echo "clang-format: ${#files[@]} files clean"
