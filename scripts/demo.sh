#!/usr/bin/env bash
# Sets up the machine, builds, and runs the main job on built-in defaults:
#   1. generates the demo paired dataset (configs/dataset/demo.yaml: 2,000 human/robot pairs in
#      8 HDF5 shards) into out/demo/dataset (a rerun skips complete shards),
#   2. inspects it: verifies every checksum, prints counts and joint histograms, and writes a
#      contact sheet of paired human/robot depth crops to out/demo/contact_sheet.png,
#   3. trains the compact Transteleop on it for 5 minutes (configs/train/demo.yaml) into
#      out/demo/run (curves, logs, checkpoints); a rerun continues that run (--resume),
#   4. scores the run on the test shards with the paper's metrics and writes the report to
#      out/demo/report (report.html, report.md, metrics.csv; docs/evaluation.md),
#   5. exports the run as a frozen model, out/demo/model.ttm (docs/model_format.md), runs `infer`
#      on three rendered depth frames (out/demo/frames), and runs the hand pipeline on the
#      synthetic source for 10 seconds, printing joints and the latency table (docs/runtime.md).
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

build/bin/transteleop export "$out/run" --checkpoint "$ckpt" --data "$out/dataset" --out "$out/model.ttm"
mkdir -p "$out/frames"
k=0
for pose in index_pip_flexion=0.2 index_pip_flexion=1.2 thumb_mcp_flexion=0.6; do
  build/bin/transteleop render --hand human --pose "$pose" --out "$out/frames/render$k" > /dev/null
  cp "$out/frames/render$k/human_depth.png" "$out/frames/frame$k.png"
  k=$((k + 1))
done
build/bin/transteleop infer --model "$out/model.ttm" --input "$out/frames"
build/bin/transteleop hand --model "$out/model.ttm" --source synthetic --seconds 10
echo "demo: model $out/model.ttm; infer ran on $out/frames/*.png; hand pipeline ran 10 s (docs/runtime.md)"
