#!/usr/bin/env bash
# Sets up the machine, builds, and runs every test: the Release build, then the same tests
# under AddressSanitizer + UndefinedBehaviorSanitizer.   scripts/test.sh [--no-asan]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
asan=1
[ "${1:-}" = "--no-asan" ] && asan=0

scripts/setup.sh
(cd build && ctest --output-on-failure -j2)
if ((asan)); then
  scripts/setup.sh --asan
  # The checks against PyTorch (*TorchTest: Adam, the compact and paper networks, GANteleop) run
  # once, in the Release build above: they are slow, exercise no code the other tests under ASan
  # do not, and their bounds are set on the Release build's rounding (the sanitizer build's -O1
  # rounds differently, which the near-zero gradients of the GANteleop check measure).
  # The runtime-only install check (RuntimeOnlyInstall) builds a Release tree of its own: once.
  (cd build-asan && ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions="$root/tests/lsan.supp" ctest --output-on-failure -j2 -E 'TorchTest|RuntimeOnlyInstall')
fi
