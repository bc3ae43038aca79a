#!/bin/sh
# Make a Chromium available to the Playwright browser tests.
# Order: an existing Debian/Ubuntu chromium, Playwright's own Chromium, then
# apt-get (as root, on Debian-like systems), then `playwright install chromium`.
set -eu
PY=${PYTHON:-python3}
for exe in /usr/bin/chromium /usr/bin/chromium-browser; do
    if [ -x "$exe" ]; then echo "browser: $exe"; exit 0; fi
done
if "$PY" - <<'PYEOF' 2>/dev/null
import os, sys
from playwright.sync_api import sync_playwright
with sync_playwright() as p:
    sys.exit(0 if os.path.exists(p.chromium.executable_path) else 1)
PYEOF
then
    echo "browser: Playwright's Chromium"; exit 0
fi
if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "browser: installing Debian's chromium with apt-get"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium
    [ -x /usr/bin/chromium ] && exit 0
fi
echo "browser: downloading Playwright's Chromium"
"$PY" -m playwright install chromium
