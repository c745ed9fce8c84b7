#!/usr/bin/env bash
# Sets up a Debian 12 machine for transteleop and builds it (Release, into build/).
#   scripts/setup.sh [--asan] [--cli] [--no-build]
# 1. installs the Debian packages the project needs (only the missing ones; idempotent),
# 2. fetches the human hand mesh (WebXR generic-hand, MIT) from the npm registry into
#    .cache/assets/ and checks its SHA-256 digests against scripts/assets.sha256, and (unless
#    --cli) playwright-core for the browser tests into .cache/node/ (scripts/setup_browser.sh)
#    and onnxruntime-node for the ONNX export's tests into .cache/node/onnxruntime/
#    (scripts/setup_onnxruntime.sh),
# 3. configures and builds with CMake + Ninja (--asan: an ASan+UBSan build of the tests and the
#    CLI in build-asan/, for this CPU as the Release build is, so the sanitizers see the AVX2 and
#    AVX-512 kernels; --cli: only the transteleop command, which is all the demo runs).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

asan=0
build=1
cli_only=0
for arg in "$@"; do
  case "$arg" in
    --asan) asan=1 ;;
    --no-build) build=0 ;;
    --cli) cli_only=1 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$arg' (valid: --asan, --cli, --no-build)" >&2; exit 2 ;;
  esac
done

say() { printf '[setup] %s\n' "$*"; }
fail() { printf '[setup] FAILED: %s\n' "$*" >&2; exit 1; }

packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates nodejs npm
  libeigen3-dev libceres-dev libassimp-dev libosmesa6-dev liburdfdom-dev liburdfdom-headers-dev
  libyaml-cpp-dev libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libhdf5-dev
  libgtest-dev libgmock-dev libbenchmark-dev libdnnl-dev libopenblas-dev libopenmpi-dev openmpi-bin
  libplplot-dev plplot-driver-cairo fonts-dejavu-core chromium
  libonnx-dev libprotobuf-dev
  python3-torch python3-numpy python3-h5py python3-onnx
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# npm may come from outside Debian (a node install); only ask apt for it when npm is absent.
if command -v npm >/dev/null 2>&1; then
  kept=()
  for p in "${missing[@]}"; do [ "$p" = npm ] || [ "$p" = nodejs ] || kept+=("$p"); done
  missing=("${kept[@]}")
fi
if ((${#missing[@]})); then
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
  say "installing Debian packages: ${missing[*]}"
  $sudo apt-get update -qq || fail "apt-get update (is the Debian mirror reachable?)"
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" \
    >/tmp/transteleop-apt.log 2>&1 || { tail -20 /tmp/transteleop-apt.log >&2; fail "apt-get install ${missing[*]} (log: /tmp/transteleop-apt.log)"; }
else
  say "Debian packages: all present"
fi

# --- human hand mesh from the npm registry ------------------------------------------------------
cache="$root/.cache/assets"
if (cd "$cache" 2>/dev/null && sha256sum --quiet -c "$root/scripts/assets.sha256" >/dev/null 2>&1); then
  say "hand meshes: present, digests match"
else
  say "fetching @webxr-input-profiles/assets@1.0.20 from the npm registry"
  tmp="$(mktemp -d)"
  trap 'rm -rf "$tmp"' EXIT
  (cd "$tmp" && npm pack --silent @webxr-input-profiles/assets@1.0.20 >/dev/null 2>"$tmp/npm.log") \
    || { cat "$tmp/npm.log" >&2; fail "npm pack @webxr-input-profiles/assets@1.0.20 (is the npm registry reachable? see above)"; }
  tar -xzf "$tmp"/webxr-input-profiles-assets-1.0.20.tgz -C "$tmp" package/dist/profiles/generic-hand \
    || fail "the npm tarball has no dist/profiles/generic-hand/ folder"
  mkdir -p "$cache/generic-hand"
  cp "$tmp"/package/dist/profiles/generic-hand/{left,right}.glb "$cache/generic-hand/"
  (cd "$cache" && sha256sum -c "$root/scripts/assets.sha256") \
    || { rm -f "$cache"/generic-hand/*.glb; fail "SHA-256 of the fetched hand meshes does not match scripts/assets.sha256 (files removed)"; }
fi

# --- the browser check's driver (tests only): playwright-core from the npm registry -------------
if ((!cli_only)); then
  "$root/scripts/setup_browser.sh" || fail "the browser check's setup (scripts/setup_browser.sh)"
fi

# --- ONNX Runtime for the ONNX export's tests (tests only): onnxruntime-node from the npm registry
if ((!cli_only)); then
  "$root/scripts/setup_onnxruntime.sh" || fail "ONNX Runtime's setup (scripts/setup_onnxruntime.sh)"
fi

# --- build --------------------------------------------------------------------------------------
if ((build)); then
  if ((asan)); then
    # -O1 -g1: quick to compile, fast enough to run, file:line in sanitizer reports.
    dir=build-asan; flags=(-DCMAKE_BUILD_TYPE=None "-DCMAKE_CXX_FLAGS=-O1 -g1" -DTT_SANITIZE=ON)
  else
    dir=build; flags=(-DCMAKE_BUILD_TYPE=Release)
  fi
  # The real-URDF render tests read the team's shared assets (default: ../shared beside the checkout).
  [[ -n "${TT_SHARED_DIR:-}" ]] && flags+=("-DTT_SHARED_DIR=$TT_SHARED_DIR")
  say "building in $dir/"
  cmake -S . -B "$dir" -G Ninja "${flags[@]}" >/dev/null || fail "cmake configure ($dir)"
  # The sanitizer build is for the tests: its benchmarks would measure the instrumentation.
  targets=(); ((asan)) && targets=(core_tests plot_tests nn_tests render_tests dataset_tests train_tests eval_tests cli_tests runtime_tests
                         browser_report_page transteleop)
  ((cli_only)) && targets=(transteleop)
  ninja -C "$dir" "${targets[@]}" || fail "build ($dir)"
fi
say "done"
