#!/usr/bin/env bash
# Sets up the machine, builds, and runs the main job on built-in defaults:
#   1. generates the demo paired dataset (configs/dataset/demo.yaml: 2,000 human/robot pairs in
#      8 HDF5 shards) into out/demo/dataset (a rerun skips complete shards),
#   2. inspects it: verifies every checksum, prints counts and joint histograms, and writes a
#      contact sheet of paired human/robot depth crops to out/demo/contact_sheet.png.
# Extra arguments go to `dataset generate` (e.g. --shards 0:2 for a quicker run).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh
out=out/demo
build/bin/transteleop dataset generate --config configs/dataset/demo.yaml --out "$out/dataset" \
  --threads "$(nproc)" "$@"
build/bin/transteleop dataset inspect "$out/dataset" --sheet "$out/contact_sheet.png"
echo "demo: dataset in $out/dataset, contact sheet in $out/contact_sheet.png"
