#!/usr/bin/env bash
# Installs ONNX Runtime for the tests and the benchmark that run our exported ONNX model
# (tests/runtime/run_onnx.mjs): npm onnxruntime-node (which ships its CPU library) into
# .cache/node/onnxruntime/, a project-local folder of its own, so that npm's pruning of packages
# it did not install itself leaves scripts/setup_browser.sh's playwright-core alone. Installed
# with --ignore-scripts: its install script only fetches GPU libraries. Tests only, never the
# product. Idempotent.
#   scripts/setup_onnxruntime.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
version=1.30.0
prefix="$root/.cache/node/onnxruntime"
say() { printf '[setup_onnxruntime] %s\n' "$*"; }
fail() { printf '[setup_onnxruntime] FAILED: %s\n' "$*" >&2; exit 1; }

command -v node >/dev/null 2>&1 || fail "node is not installed (Debian nodejs; scripts/setup.sh installs it)"
command -v npm >/dev/null 2>&1 || fail "npm is not installed (Debian npm; scripts/setup.sh installs it)"

installed="$(node -p "require('$prefix/node_modules/onnxruntime-node/package.json').version" 2>/dev/null || true)"
if [ "$installed" = "$version" ]; then
  say "onnxruntime-node $version: present in $prefix"
else
  say "installing onnxruntime-node@$version into $prefix"
  mkdir -p "$prefix"
  npm install --prefix "$prefix" --no-audit --no-fund --no-save --ignore-scripts --silent \
    "onnxruntime-node@$version" \
    || fail "npm install onnxruntime-node@$version (is the npm registry reachable?)"
fi
# The package must load here (its native binding and CPU library for this platform).
node -e "require('$prefix/node_modules/onnxruntime-node')" 2>/dev/null \
  || fail "onnxruntime-node@$version is installed in $prefix but does not load on this machine"
say "onnxruntime-node $version loads"
