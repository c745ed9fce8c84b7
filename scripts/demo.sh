#!/usr/bin/env bash
# Sets up the machine, builds, and runs the main job on built-in defaults:
# a contact sheet of paired human/robot depth images in out/demo/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh
build/bin/transteleop demo --out out/demo "$@"
