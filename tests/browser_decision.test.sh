#!/bin/sh
# browser_decision.test.sh — the open-set decision on the page (tests/browser/decision.mjs):
# Debian's chromium, headless, driven by playwright-core against the real daemon
# ($SWKDD_BIN) on a loopback port with a real database. Prints "N passed, N failed".
cd "$(dirname "$0")/.." || exit 1
export SWKDD_BIN="${SWKDD_BIN:-build/swkdd}"
export PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1
if ! command -v node >/dev/null 2>&1 || [ ! -x "${CHROMIUM:-/usr/bin/chromium}" ]; then
    echo "browser_decision.test.sh: node or chromium missing (scripts/deps.sh installs them)"
    echo "0 passed, 1 failed"; exit 1
fi
if [ ! -f tests/browser/node_modules/.package-lock.json ] ||
   [ tests/browser/package-lock.json -nt tests/browser/node_modules/.package-lock.json ]; then
    (cd tests/browser && npm ci --no-audit --no-fund --loglevel=error) || {
        echo "browser_decision.test.sh: npm ci failed"; echo "0 passed, 1 failed"; exit 1; }
fi
exec node tests/browser/decision.mjs
