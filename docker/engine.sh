#!/bin/sh
# A Docker engine for `make docker`, `make docker-base` and the docker tests.
#   docker/engine.sh           exit 0 if an engine answers; else, as root, install Debian's
#                              docker.io (and docker-compose) when missing and start dockerd;
#                              exit 1 with one line on stderr naming what is missing
# The engine it starts: vfs storage by default (works inside containers and on any file
# system; VBI_DOCKERD_STORAGE=overlay2 where the kernel mounts overlayfs on the data root's
# file system: layers shared, not copied, docs/docker.md), no iptables and no bridge (the
# compose file uses host networking only); its log and pid in $VBI_DOCKERD_DIR (default
# /tmp/vbi-dockerd). It keeps running: stop it with
#   kill "$(cat /tmp/vbi-dockerd/dockerd.pid)"
set -u
DIR=${VBI_DOCKERD_DIR:-/tmp/vbi-dockerd}
STORAGE=${VBI_DOCKERD_STORAGE:-vfs}
SUDO=$([ "$(id -u)" = 0 ] || echo sudo)

if ! command -v docker >/dev/null 2>&1 || ! command -v docker-compose >/dev/null 2>&1; then
    if [ "$(id -u)" != 0 ] && ! sudo -n true 2>/dev/null; then
        echo "docker/engine.sh: no docker client or docker-compose, and not root to install Debian's docker.io" >&2
        exit 1
    fi
    echo "installing Debian's docker.io and docker-compose" >&2
    $SUDO apt-get update -qq && $SUDO apt-get install -y -qq docker.io docker-compose >&2 || exit 1
fi
docker info >/dev/null 2>&1 && exit 0

if ! command -v dockerd >/dev/null 2>&1; then
    echo "docker/engine.sh: a docker client but no engine answers, and no dockerd here (apt-get install docker.io)" >&2
    exit 1
fi
if [ "$(id -u)" != 0 ]; then
    echo "docker/engine.sh: no Docker engine answers, and starting dockerd needs root" >&2
    exit 1
fi
mkdir -p "$DIR"
echo "starting dockerd ($STORAGE storage, no bridge); log: $DIR/dockerd.log" >&2
setsid dockerd --storage-driver "$STORAGE" --iptables=false --bridge=none \
    --pidfile "$DIR/dockerd.pid" >"$DIR/dockerd.log" 2>&1 </dev/null &
pid=$!
i=0
while [ $i -lt 60 ]; do
    docker info >/dev/null 2>&1 && exit 0
    if ! kill -0 "$pid" 2>/dev/null; then # it ended: its last line says why (a storage driver this file system lacks, ...)
        echo "docker/engine.sh: dockerd ended: $(tail -n 1 "$DIR/dockerd.log")" >&2
        exit 1
    fi
    sleep 1
    i=$((i + 1))
done
echo "docker/engine.sh: dockerd did not answer within 60 s; see $DIR/dockerd.log" >&2
exit 1
