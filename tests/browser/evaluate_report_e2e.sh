#!/usr/bin/env bash
# The evaluation report in a browser (ctest label "browser"): the real CLI generates the demo
# shards, trains a tiny Transteleop for a few steps, runs `transteleop evaluate` on it, and headless
# Chromium opens REPORT/report.html: it must render with every figure (five plots and the gallery)
# loaded.
#   evaluate_report_e2e.sh TRANSTELEOP_BINARY REPO_ROOT WORK_DIR
set -euo pipefail
cli="$1"; root="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
"$cli" dataset generate --config "$root/configs/dataset/demo.yaml" --out "$work/data" --threads 2 --quiet
cat > "$work/tiny.yaml" <<'YAML'
model:
  kind: transteleop
  base_channels: 4
  residual_blocks: 1
  pose_width: 32
  zr_width: 32
  joint_hidden: [32, 16]
train:
  epochs: 1
  batch_size: 16
  max_steps: 6
  threads: 2
YAML
"$cli" train --config "$work/tiny.yaml" --data "$work/data" --out "$work/run" 2>/dev/null
"$cli" evaluate --runs "$work/run" --names tiny --checkpoint last.ckpt --data "$work/data" \
  --split test --out "$work/report" --threads 2 > "$work/summary.txt"
grep -q "^tiny  *transteleop" "$work/summary.txt" || { echo "no summary row for the run"; cat "$work/summary.txt"; exit 1; }
node "$root/tests/browser/check_html.mjs" "$work/report/report.html" --min-images=6
