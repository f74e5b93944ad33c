#!/usr/bin/env bash
# demlab's services in containers, with podman and podman-compose from Debian. No registry is needed:
# the Debian 12 base image is made here with debootstrap, from the Debian mirror this machine's apt
# uses, and kept in podman's store (made once per machine).
#   scripts/containers.sh base                   the base image localhost/demlab-debian12:bookworm
#   scripts/containers.sh build                  base, then demlab-base and the three service images,
#                                                with the programs of build/ (run scripts/build.sh first;
#                                                DEMLAB_BUILD_DIR names another build folder)
#   scripts/containers.sh run [SCENARIO] OUT     build, then docker/compose.yaml's three containers to the
#                                                end of the run; the results folder copied to OUT
# Exit code of `run`: the load-controller's (0 complete). Needs root (debootstrap, rootful podman).
# Runtime: runc with cgroupfs and explicit ulimits, which run on hosts whose cgroups are in hybrid mode
# (crun fails there: setrlimit is refused).
set -euo pipefail
cd "$(dirname "$0")/.."

BASE=localhost/demlab-debian12:bookworm
RUNTIME_PACKAGES=libzmq5,libprotobuf32,libhdf5-103-1,libgomp1,libtomlplusplus3,libcpp-httplib0.11
PODMAN=(podman --runtime runc --cgroup-manager=cgroupfs)
RUN_ARGS="--ulimit nofile=1024:1024 --ulimit nproc=1000:1000"

die() { echo "containers.sh: $*" >&2; exit 2; }

# The Debian mirror apt uses here (deb822 .sources first, then sources.list).
mirror() {
  local m=""
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -e "$f" ] || continue
    m=$(awk '/^URIs:/ && $2 !~ /security/ {print $2; exit}' "$f")
    [ -n "$m" ] && break
  done
  if [ -z "$m" ] && [ -e /etc/apt/sources.list ]; then
    m=$(awk '$1 == "deb" && $0 !~ /security/ {for (i = 2; i <= NF; i++) if ($i ~ /^(http|https|ftp|file):/) {print $i; exit}}' /etc/apt/sources.list)
  fi
  [ -n "$m" ] || die "no Debian mirror found in /etc/apt/sources.list(.d); debootstrap needs one"
  echo "$m"
}

make_base() {
  if podman image exists "$BASE"; then return; fi
  command -v debootstrap >/dev/null || die "debootstrap is missing (bash scripts/install-deps.sh installs it)"
  local root
  root=$(mktemp -d /tmp/demlab-rootfs.XXXXXX)
  echo "containers.sh: debootstrap bookworm (minbase + the runtime libraries) into $root"
  debootstrap --variant=minbase --include="$RUNTIME_PACKAGES" bookworm "$root" "$(mirror)" > "$root.log" 2>&1 \
    || { tail -20 "$root.log" >&2; rm -rf "$root"; die "debootstrap failed (log above)"; }
  rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/*
  tar -C "$root" -c . | "${PODMAN[@]}" import - "$BASE" > /dev/null
  rm -rf "$root" "$root.log"
  echo "containers.sh: made $BASE"
}

compose() {
  podman-compose -p "$PROJECT" --podman-args "--runtime runc --cgroup-manager=cgroupfs" --podman-run-args "$RUN_ARGS" \
    -f docker/compose.yaml "$@"
}

# The programs come from DEMLAB_BUILD_DIR (default build/), staged with the scenarios into a small
# build context laid out as docker/base.Dockerfile expects.
build_images() {
  make_base
  local bin=${DEMLAB_BUILD_DIR:-build} ctx
  ctx=$(mktemp -d /tmp/demlab-context.XXXXXX)
  for p in solver/dem-solver controller/load-controller analyzer/analyzer cli/demlab; do
    [ -x "$bin/$p" ] || { rm -rf "$ctx"; die "$bin/$p not found; build first (bash scripts/build.sh)"; }
    mkdir -p "$ctx/build/$(dirname "$p")"
    cp "$bin/$p" "$ctx/build/$p"
  done
  cp -r scenarios "$ctx/"
  "${PODMAN[@]}" build -q -f docker/base.Dockerfile -t localhost/demlab-base "$ctx" > /dev/null \
    || { rm -rf "$ctx"; die "podman build of docker/base.Dockerfile failed"; }
  rm -rf "$ctx"
  compose build > /dev/null || die "podman-compose build of docker/compose.yaml failed (rerun: podman-compose -f docker/compose.yaml build)"
  echo "containers.sh: built localhost/demlab-base and the solver, analyzer and controller images"
}

cmd=${1:-}
shift || true
PROJECT=${DEMLAB_COMPOSE_PROJECT:-demlab}
case "$cmd" in
  base) make_base ;;
  build) build_images ;;
  run)
    [ $# -ge 1 ] && [ $# -le 2 ] || die "usage: containers.sh run [SCENARIO] OUT"
    scenario=scenarios/quick.toml
    if [ $# -eq 2 ]; then scenario=$1; shift; fi
    out=$1
    case "$scenario" in scenarios/*.toml) ;; *) die "the scenario must be one of scenarios/*.toml (the images hold that folder), not '$scenario'" ;; esac
    [ -f "$scenario" ] || die "$scenario not found"
    build_images
    export DEMLAB_SCENARIO=$scenario
    compose down -v > /dev/null 2>&1 || true
    set +e
    compose up --abort-on-container-exit --exit-code-from controller > "${out%/}.compose.log" 2>&1
    up=$?
    set -e
    # the run's outcome is the load-controller's exit code, read from its container: podman-compose 1.0
    # returns whichever container it saw stop first (measured: 255 from the analyzer it stopped)
    code=$("${PODMAN[@]}" inspect --format '{{.State.ExitCode}}' "${PROJECT}_controller_1" 2>/dev/null || echo "$up")
    # a container that never started reads exit code 0: its state says it was never run
    state=$("${PODMAN[@]}" inspect --format '{{.State.Status}}' "${PROJECT}_controller_1" 2>/dev/null || echo missing)
    if [ "$state" != "exited" ]; then
      echo "containers.sh: the load-controller's container never ran (state: $state); see ${out%/}.compose.log" >&2
      [ "$code" = 0 ] && code=1
    fi
    volume=$("${PODMAN[@]}" volume inspect --format '{{.Mountpoint}}' "${PROJECT}_results" 2>/dev/null || true)
    mkdir -p "$out"
    if [ -n "$volume" ] && [ -d "$volume/run" ]; then cp -a "$volume/run/." "$out/"; fi
    compose down -v > /dev/null 2>&1 || true
    echo "containers.sh: run of $scenario in containers ended with $code; results in $out, log ${out%/}.compose.log"
    exit "$code"
    ;;
  *) die "usage: containers.sh base | build | run [SCENARIO] OUT" ;;
esac
