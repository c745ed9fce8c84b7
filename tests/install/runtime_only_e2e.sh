#!/usr/bin/env bash
# The robot's runtime-only install (ctest label "install"): configure the source tree with
# -DTT_RUNTIME_ONLY=ON, build and `cmake --install` it into a prefix, then check that the installed
# `transteleop` links no trainer, dataset, MPI, HDF5 or ONNX library, offers only the runtime
# subcommands, and runs a model exported by the full build: `infer` gives the full build's joints
# for the same frame, and `hand` runs the pipeline with the installed configs/runtime/hand.yaml.
#   runtime_only_e2e.sh FULL_TRANSTELEOP_BINARY REPO_ROOT WORK_DIR
set -euo pipefail
cli="$1"; root="$2"; work="$3"
fail() { echo "runtime_only_e2e: $*" >&2; exit 1; }
rm -rf "$work"; mkdir -p "$work"

# A model to run: the demo shards, a tiny Transteleop trained for a few steps, exported.
"$cli" dataset generate --config "$root/configs/dataset/demo.yaml" --out "$work/data" --threads 2 --quiet
cat > "$work/tiny.yaml" <<'YAML'
model: {kind: transteleop, base_channels: 4, residual_blocks: 1, pose_width: 32, zr_width: 32,
        joint_hidden: [32, 16]}
train: {epochs: 1, batch_size: 16, max_steps: 4, threads: 2}
YAML
"$cli" train --config "$work/tiny.yaml" --data "$work/data" --out "$work/run" > /dev/null 2>&1
"$cli" export "$work/run" --checkpoint last.ckpt --data "$work/data" --out "$work/model.ttm" --precision bf16
"$cli" render --hand human --pose index_pip_flexion=0.9 --out "$work/render" > /dev/null
mkdir -p "$work/frames"; cp "$work/render/human_depth.png" "$work/frames/f0.png"

# The runtime-only build and install.
cmake -S "$root" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DTT_RUNTIME_ONLY=ON \
  -DTT_ASSET_CACHE="$root/.cache/assets" > "$work/cmake.log" || { cat "$work/cmake.log"; fail "configure"; }
ninja -C "$work/build" -j2 > "$work/build.log" || { tail -30 "$work/build.log"; fail "build"; }
cmake --install "$work/build" --prefix "$work/prefix" > /dev/null
bin="$work/prefix/bin/transteleop"
[ -f "$work/prefix/share/transteleop/configs/runtime/hand.yaml" ] || fail "configs/runtime/hand.yaml not installed"

needed="$(readelf -d "$bin" | grep NEEDED)"
if grep -Eiq "mpi|hdf5|onnx|protobuf|ceres|urdf|plplot" <<<"$needed"; then
  echo "$needed"; fail "the runtime-only binary links a library it must not"
fi
help="$("$bin" --help)"
grep -q "infer" <<<"$help" && grep -q "hand" <<<"$help" || fail "runtime subcommands missing: $help"
if grep -Eq "^  (train|dataset|evaluate|ablate|export) " <<<"$help"; then fail "non-runtime subcommand in: $help"; fi

# Same frame, same model: the installed runtime prints the full build's joints.
"$cli" infer --model "$work/model.ttm" --input "$work/frames" --json 2>/dev/null | sed 's/, "latency_ms".*//' > "$work/full.jsonl"
"$bin" infer --model "$work/model.ttm" --input "$work/frames" --json 2>/dev/null | sed 's/, "latency_ms".*//' > "$work/runtime.jsonl"
grep -q '"rh_THJ1"' "$work/runtime.jsonl" || { cat "$work/runtime.jsonl"; fail "no joints from the runtime build"; }
cmp -s "$work/full.jsonl" "$work/runtime.jsonl" || { diff "$work/full.jsonl" "$work/runtime.jsonl"; fail "joints differ"; }

"$bin" hand --model "$work/model.ttm" --source synthetic --seconds 2 \
  --config "$work/prefix/share/transteleop/configs/runtime/hand.yaml" > "$work/hand.txt" 2>&1 \
  || { cat "$work/hand.txt"; fail "hand pipeline"; }
grep -q "^inference " "$work/hand.txt" && grep -q "new commands" "$work/hand.txt" \
  || { cat "$work/hand.txt"; fail "no latency table from the hand pipeline"; }
echo "runtime-only install: OK"
