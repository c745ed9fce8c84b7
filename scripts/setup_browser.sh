#!/usr/bin/env bash
# Installs what the browser check (tests/browser/check_html.mjs, ctest label "browser") drives:
# playwright-core from the npm registry into .cache/node/, a project-local folder, for Debian's
# chromium (/usr/bin/chromium; playwright-core downloads no browser of its own). Idempotent.
#   scripts/setup_browser.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
version=1.66.1
prefix="$root/.cache/node"
say() { printf '[setup_browser] %s\n' "$*"; }
fail() { printf '[setup_browser] FAILED: %s\n' "$*" >&2; exit 1; }

command -v node >/dev/null 2>&1 || fail "node is not installed (Debian nodejs; scripts/setup.sh installs it)"
command -v npm >/dev/null 2>&1 || fail "npm is not installed (Debian npm; scripts/setup.sh installs it)"
[ -x /usr/bin/chromium ] || fail "/usr/bin/chromium is missing (Debian chromium: apt-get install chromium)"

installed="$(node -p "require('$prefix/node_modules/playwright-core/package.json').version" 2>/dev/null || true)"
if [ "$installed" = "$version" ]; then
  say "playwright-core $version: present in $prefix"
else
  say "installing playwright-core@$version into $prefix"
  mkdir -p "$prefix"
  PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm install --prefix "$prefix" --no-audit --no-fund --no-save \
    --silent "playwright-core@$version" \
    || fail "npm install playwright-core@$version (is the npm registry reachable?)"
fi
say "chromium: $(/usr/bin/chromium --version 2>/dev/null || echo 'present')"
