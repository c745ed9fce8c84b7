#!/usr/bin/env bash
# Sets up the machine, builds, and runs the main job on built-in defaults:
#   1. generates the demo paired dataset (configs/dataset/demo.yaml: 2,000 human/robot pairs in
#      8 HDF5 shards) into out/demo/dataset (a rerun skips complete shards),
#   2. inspects it: verifies every checksum, prints counts and joint histograms, and writes a
#      contact sheet of paired human/robot depth crops to out/demo/contact_sheet.png,
#   3. trains the compact Transteleop on it for 5 minutes (configs/train/demo.yaml) into
#      out/demo/run (curves, logs, checkpoints); a rerun continues that run (--resume),
#   4. scores the run on the test shards with the paper's metrics and writes the report to
#      out/demo/report (report.html, report.md, metrics.csv; docs/evaluation.md).
# Extra arguments go to `dataset generate` (e.g. --shards 0:2 for a quicker run; training then
# waits for a later run: it needs the validation shard, shard 6 of the demo config).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh --cli
out=out/demo
build/bin/transteleop dataset generate --config configs/dataset/demo.yaml --out "$out/dataset" \
  --threads "$(nproc)" "$@"
build/bin/transteleop dataset inspect "$out/dataset" --sheet "$out/contact_sheet.png"
echo "demo: dataset in $out/dataset, contact sheet in $out/contact_sheet.png"
if [ ! -d "$out/dataset/val" ]; then
  echo "demo: no validation shards generated (--shards?): training skipped"
  exit 0
fi
resume=()
[ -f "$out/run/last.ckpt" ] && resume=(--resume)
status=0
build/bin/transteleop train --config configs/train/demo.yaml --data "$out/dataset" --out "$out/run" \
  "${resume[@]}" || status=$?
# 130: stopped by Ctrl-C, with a checkpoint.
[ "$status" -eq 0 ] || [ "$status" -eq 130 ] || exit "$status"
echo "demo: training run in $out/run: loss curve $out/run/loss_curve.png, per-epoch log $out/run/log.csv,"
echo "      checkpoints $out/run/last.ckpt and $out/run/best.ckpt"
if [ ! -d "$out/dataset/test" ]; then
  echo "demo: no test shards generated (--shards?): evaluation skipped"
  exit 0
fi
# best.ckpt is written at each epoch end; a run stopped inside its first epoch has only last.ckpt.
ckpt=best.ckpt
[ -f "$out/run/best.ckpt" ] || ckpt=last.ckpt
build/bin/transteleop evaluate --runs "$out/run" --names demo --checkpoint "$ckpt" \
  --data "$out/dataset" --split test --out "$out/report" --title "Demo: compact Transteleop"
echo "demo: evaluation report in $out/report/report.html (also report.md, metrics.csv)"
