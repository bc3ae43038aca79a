#!/bin/sh
# Make HAProxy available to `make classroom PROCS=N` and to its loopback test.
# Order: an haproxy already on the PATH, then Debian's package with apt-get (as root, on
# Debian-like systems; the package's own service is neither needed nor started by us).
# Without root or apt-get it says so and exits 0: one process is served as before, and the
# test of the proxy skips with this reason.
set -eu
if command -v haproxy >/dev/null 2>&1; then
    echo "proxy: $(command -v haproxy)"; exit 0
fi
if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "proxy: installing Debian's haproxy with apt-get"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends haproxy
    command -v haproxy >/dev/null 2>&1 && exit 0
fi
echo "proxy: haproxy is not installed and cannot be installed here (needs root and apt-get);" \
     "install it with your package manager (e.g. sudo apt-get install haproxy) to serve PROCS > 1"
