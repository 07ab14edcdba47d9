#!/bin/sh
# Peer comparison of issue 5 (see README.md here): our `dem bench`, YADE and LIGGGHTS
# on the same settled bed. All arguments go to run.py, e.g.
#   bench/peers/run.sh --particles 2000 10000 --steps 1000
# On a fresh Debian 12 (as root) it installs python3, yade and liggghts with apt-get
# when they are missing, and builds target/release/dem when it is missing.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v python3 >/dev/null 2>&1; then
    if [ "$(id -u)" -ne 0 ]; then
        echo "python3 is missing: apt-get install -y python3" >&2
        exit 1
    fi
    export DEBIAN_FRONTEND=noninteractive
    apt-get update >/dev/null
    apt-get install -y --no-install-recommends python3 >/dev/null
fi
exec python3 "$here/run.py" "$@"
