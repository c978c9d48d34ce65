#!/usr/bin/env bash
# Build (or reuse) the host LAMMPS that pericrack plugs into.
#
# Result: a prefix with bin/lmp, lib/liblammps.so, python/lammps and the full source tree, plus
# env.sh to source. The prefix lives in a cache outside the repository, keyed by the LAMMPS version
# and the build options, and is reused when complete (a marker written last proves completeness).
#
# Variables (all optional):
#   PERICRACK_LAMMPS       which Debian LAMMPS to build: 2026 (4Jul2026, sid; the default),
#                          2025 (4Feb2025, trixie) or 2021 (29Sep2021 update 2, bookworm)
#   PERICRACK_CACHE        cache folder (default: ${XDG_CACHE_HOME:-$HOME/.cache}/pericrack)
#   PERICRACK_LAMMPS_SRC   your own LAMMPS source tree (the folder holding src/ and cmake/); built here
#   PERICRACK_LAMMPS_BUILD your own LAMMPS build folder (needs liblammps.so, lmp; PLUGIN+PERI); then
#                          PERICRACK_LAMMPS_SRC must name its source tree; nothing is built
#   PERICRACK_JOBS         parallel compile jobs (default: nproc)
#   PERICRACK_FETCH_ONLY=1 only fetch (or find) the Debian source tree and print its path
#   PERICRACK_NO_APT=1     do not install packages nor add apt sources (they must already be there)
#   PERICRACK_DEBIAN_MIRROR  the Debian archive of the deb-src entry this script adds (default: the
#                          one the machine's apt sources use for its own suite, see debian_mirror)
# Prints the path of env.sh on its last line.
# `bootstrap-lammps.sh --print-mirror [APT_DIR]` only prints that mirror (APT_DIR default /etc/apt).
set -euo pipefail

die() { echo "bootstrap-lammps: error: $*" >&2; exit 1; }
log() { echo "bootstrap-lammps: $*" >&2; }

CACHE=${PERICRACK_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/pericrack}
JOBS=${PERICRACK_JOBS:-$(nproc)}
HOST=${PERICRACK_LAMMPS:-2026}
case "$HOST" in   # Debian version, suite, source folder in the cache
  2021) DEBIAN_VERSION="20220106.git7586adbb6a+ds1-2"; SUITE=bookworm; SRC_DIR="$CACHE/source" ;;
  2025) DEBIAN_VERSION="20250204+dfsg.1-2"; SUITE=trixie; SRC_DIR="$CACHE/source-2025" ;;
  2026) DEBIAN_VERSION="20260704+dfsg-2"; SUITE=sid; SRC_DIR="$CACHE/source-2026" ;;
  *) die "PERICRACK_LAMMPS=$HOST: expected 2021, 2025 or 2026" ;;
esac
APT_PACKAGES="build-essential cmake dpkg-dev openmpi-bin libopenmpi-dev python3-dev python3-numpy
  python3-pytest python3-matplotlib python3-mpi4py python3-ase python3-distributed python3-setuptools python3-venv python3-pip python3-wheel
  libpng-dev libjpeg-dev libgtest-dev zlib1g-dev"
CMAKE_OPTIONS="-DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=on -DBUILD_MPI=on -DBUILD_OMP=on
  -DPKG_PERI=on -DPKG_PLUGIN=on -DPKG_OPENMP=on -DPKG_PYTHON=on -DLAMMPS_EXCEPTIONS=on
  -DWITH_PNG=on -DWITH_JPEG=on -DWITH_FFMPEG=off -DWITH_GZIP=on -DLAMMPS_SIZES=smallbig
  -DPython_EXECUTABLE=/usr/bin/python3 -DBUILD_TOOLS=off -DBUILD_DOC=off"

install_deps() {
  [ "${PERICRACK_NO_APT:-0}" = 1 ] && return 0
  local missing=""
  for p in $APT_PACKAGES; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
  [ -z "$missing" ] && return 0
  [ "$(id -u)" = 0 ] || die "missing packages:$missing (run as root or install them; PERICRACK_NO_APT=1 skips this)"
  log "installing:$missing"
  DEBIAN_FRONTEND=noninteractive apt-get update -q >&2
  # shellcheck disable=SC2086
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $missing >&2 \
    || die "apt-get install failed for:$missing"
}

debian_mirror() {   # apt_dir -> the URI of the machine's Debian archive, from its own apt sources
  # deb822 (sources.list.d/*.sources) first, then one-line (sources.list, sources.list.d/*.list):
  # the first enabled `deb` entry of a suite that is not a -security/-updates/-backports one
  local dir=$1 uri f
  for f in "$dir"/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    uri=$(awk 'BEGIN{RS=""; FS="\n"}
      { types=""; uris=""; suites=""; enabled="yes"
        for (i = 1; i <= NF; i++) {
          line = $i; if (line ~ /^[ \t]*#/) continue
          split(line, kv, ":"); key = tolower(kv[1]); val = substr(line, length(kv[1]) + 2); gsub(/^[ \t]+/, "", val)
          if (key == "types") types = val; else if (key == "uris") uris = val
          else if (key == "suites") suites = val; else if (key == "enabled") enabled = tolower(val)
        }
        if (enabled == "no" || (" " types " ") !~ / deb / || uris == "") next
        n = split(suites, s, /[ \t]+/)
        for (k = 1; k <= n; k++) if (s[k] != "" && s[k] !~ /-(security|updates|backports)$/ && s[k] !~ /\//) {
          split(uris, u, /[ \t]+/); print u[1]; exit }
      }' "$f")
    [ -n "$uri" ] && { echo "${uri%/}"; return 0; }
  done
  for f in "$dir/sources.list" "$dir"/sources.list.d/*.list; do
    [ -f "$f" ] || continue
    uri=$(awk '$1 == "deb" { k = 2; if ($k ~ /^\[/) { while (k <= NF && $k !~ /\]$/) k++; k++ }
      if ($(k + 1) !~ /-(security|updates|backports)$/ && $(k + 1) !~ /\//) { print $k; exit } }' "$f")
    [ -n "$uri" ] && { echo "${uri%/}"; return 0; }
  done
  return 1
}

if [ "${1:-}" = --print-mirror ]; then
  debian_mirror "${2:-/etc/apt}" || die "no Debian archive in the apt sources of ${2:-/etc/apt}"
  exit 0
fi

enable_deb_src() {   # a deb-src entry for $SUITE main, unless one exists (PERICRACK_NO_APT=1: never added)
  local f
  [ "${PERICRACK_NO_APT:-0}" = 1 ] && return 0
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    # a stanza with Types deb-src whose Suites name $SUITE
    awk -v s="$SUITE" 'BEGIN{RS=""} /Types:[^\n]*deb-src/ && $0 ~ ("Suites:[^\n]*[ ]" s "([ \n]|$)") {f=1} END{exit !f}' "$f" \
      && return 0
  done
  grep -Eqs "^deb-src .* $SUITE( |\$)" /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null && return 0
  local mirror=${PERICRACK_DEBIAN_MIRROR:-}
  [ -n "$mirror" ] || mirror=$(debian_mirror /etc/apt) \
    || die "no Debian archive in the apt sources of /etc/apt: set PERICRACK_DEBIAN_MIRROR to your mirror"
  log "adding a deb-src entry for $SUITE main from $mirror"
  local name=pericrack-src.sources
  [ "$SUITE" = bookworm ] || name="pericrack-src-$SUITE.sources"
  cat > "/etc/apt/sources.list.d/$name" <<SRC
Types: deb-src
URIs: $mirror
Suites: $SUITE
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
  DEBIAN_FRONTEND=noninteractive apt-get update -q >&2
}

# apt-get source needs the .dsc, which the archive does not always serve for trixie/sid: then take
# the orig tarball's URI and SHA256 from `apt-get source --print-uris`, download and check it.
fetch_orig_tarball() {   # dir
  local line uri file sum tmp
  line=$(cd "$1" && apt-get source --print-uris -q "lammps=$DEBIAN_VERSION" 2>/dev/null | grep "\.orig\.tar\." | head -n1) \
    || die "apt-get source --print-uris lammps=$DEBIAN_VERSION lists no orig tarball (is the deb-src entry for $SUITE there?)"
  uri=$(echo "$line" | awk '{print $1}' | tr -d "'")
  file=$(echo "$line" | awk '{print $2}')
  sum=$(echo "$line" | awk '{print $4}' | sed 's/^SHA256://')
  [ ${#sum} = 64 ] || die "no SHA256 for $file in: $line"
  log "downloading $uri"
  curl -fsSL --retry 3 -o "$1/$file.part" "$uri" || die "download of $uri failed"
  echo "$sum  $1/$file.part" | sha256sum -c --quiet - >&2 || die "SHA256 of $file does not match Debian's index ($sum)"
  mv "$1/$file.part" "$1/$file"
  # some orig tarballs have no top-level folder: unpack into one
  tmp="$1/lammps-${DEBIAN_VERSION%-*}"
  mkdir -p "$tmp"
  tar -xf "$1/$file" -C "$tmp" || die "unpacking $file failed"
  if [ ! -d "$tmp/src" ] && [ "$(find "$tmp" -mindepth 1 -maxdepth 1 | wc -l)" = 1 ]; then
    local inner; inner=$(find "$tmp" -mindepth 1 -maxdepth 1 -type d)
    mv "$inner" "$tmp.inner" && rmdir "$tmp" && mv "$tmp.inner" "$tmp"
  fi
  rm -f "$1/$file"
}

fetch_source() {   # -> prints the source tree path
  local dir="$SRC_DIR" tree
  tree=$(find "$dir" -maxdepth 2 -name .pericrack-complete -printf '%h\n' 2>/dev/null | head -n1)
  if [ -n "$tree" ]; then echo "$tree"; return; fi
  [ "$(id -u)" = 0 ] || die "fetching the LAMMPS source needs root for apt (or set PERICRACK_LAMMPS_SRC)"
  enable_deb_src
  rm -rf "$dir"; mkdir -p "$dir"
  if ! (cd "$dir" && apt-get source -q "lammps=$DEBIAN_VERSION" >&2); then
    log "apt-get source lammps=$DEBIAN_VERSION did not complete; fetching the orig tarball by its checksum"
    rm -rf "$dir"; mkdir -p "$dir"
    fetch_orig_tarball "$dir"
  fi
  tree=$(find "$dir" -maxdepth 1 -type d -name 'lammps-*' | head -n1)
  [ -n "$tree" ] && [ -d "$tree/src/PERI" ] && [ -d "$tree/cmake" ] || die "unpacked source has no src/PERI or cmake/ in $dir"
  touch "$tree/.pericrack-complete"
  echo "$tree"
}

write_env() {   # prefix src libdir bindir pythondir builddir (holds the host's CMakeCache.txt)
  cat > "$1/env.sh" <<ENV
# generated by tools/bootstrap-lammps.sh; source it
# (PERICRACK_HOST_*, not the PERICRACK_LAMMPS_* inputs: a sourced shell must not redirect the bootstrap)
export PERICRACK_HOST_PREFIX="$1"
export PERICRACK_HOST_SRC="$2"
export PERICRACK_HOST_BUILD="$6"
export PATH="$4:\${PATH}"
export LD_LIBRARY_PATH="$3\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
export PYTHONPATH="$5\${PYTHONPATH:+:\$PYTHONPATH}"
ENV
}

host_libdir() {   # prefix -> the folder cmake --install put liblammps.so in
  if [ -e "$1/lib64/liblammps.so" ]; then echo "$1/lib64"; else echo "$1/lib"; fi
}

check_host() {   # src libdir
  [ -f "$1/src/lammpsplugin.h" ] || die "$1 is not a LAMMPS source tree with the PLUGIN package (no src/lammpsplugin.h)"
  [ -f "$1/src/PERI/fix_peri_neigh.h" ] || die "$1/src/PERI/fix_peri_neigh.h missing: the tree lacks the PERI package"
  [ -f "$2/liblammps.so" ] || die "no liblammps.so in $2: LAMMPS must be built with BUILD_SHARED_LIBS=on"
}

install_deps
mkdir -p "$CACHE"

if [ -n "${PERICRACK_LAMMPS_BUILD:-}" ]; then
  [ -n "${PERICRACK_LAMMPS_SRC:-}" ] || die "PERICRACK_LAMMPS_BUILD needs PERICRACK_LAMMPS_SRC (the source tree it was built from)"
  b=$(cd "$PERICRACK_LAMMPS_BUILD" && pwd) || die "cannot enter $PERICRACK_LAMMPS_BUILD"
  s=$(cd "$PERICRACK_LAMMPS_SRC" && pwd) || die "cannot enter $PERICRACK_LAMMPS_SRC"
  check_host "$s" "$b"
  grep -q 'PKG_PLUGIN:BOOL=on\|PKG_PLUGIN:BOOL=ON' "$b/CMakeCache.txt" 2>/dev/null \
    || log "warning: $b/CMakeCache.txt does not show PKG_PLUGIN=on"
  prefix="$CACHE/user-build"; mkdir -p "$prefix"
  write_env "$prefix" "$s" "$b" "$b" "$s/python" "$b"
  echo "$prefix/env.sh"; exit 0
fi

if [ -n "${PERICRACK_LAMMPS_SRC:-}" ]; then
  src=$(cd "$PERICRACK_LAMMPS_SRC" && pwd) || die "cannot enter $PERICRACK_LAMMPS_SRC"
  [ -d "$src/cmake" ] || die "$src has no cmake/ folder: point PERICRACK_LAMMPS_SRC at the LAMMPS top folder"
  version=$(sed -n 's/.*LAMMPS_VERSION "\(.*\)".*/\1/p' "$src/src/version.h" | tr ' ' '_')
else
  src=$(fetch_source)
  [ "${PERICRACK_FETCH_ONLY:-0}" = 1 ] && { echo "$src"; exit 0; }
  version="debian-$DEBIAN_VERSION"
fi
key=$(printf '%s\n%s\n%s\n' "$version" "$src" "$CMAKE_OPTIONS" | sha256sum | cut -c1-12)
prefix="$CACHE/lammps-${version//[^A-Za-z0-9._-]/_}-$key"

if [ -f "$prefix/.complete" ]; then
  log "reusing $prefix"
  write_env "$prefix" "$src" "$(host_libdir "$prefix")" "$prefix/bin" "$prefix/python" "$prefix/build"
  echo "$prefix/env.sh"; exit 0
fi

log "building LAMMPS ($version) into $prefix with $JOBS jobs"
rm -rf "$prefix"; mkdir -p "$prefix"
build="$prefix/build"
# shellcheck disable=SC2086
cmake -S "$src/cmake" -B "$build" -DCMAKE_INSTALL_PREFIX="$prefix" $CMAKE_OPTIONS >"$prefix/configure.log" 2>&1 \
  || { tail -n 30 "$prefix/configure.log" >&2; die "cmake configure failed (log: $prefix/configure.log)"; }
cmake --build "$build" -j "$JOBS" >"$prefix/build.log" 2>&1 \
  || { tail -n 30 "$prefix/build.log" >&2; die "LAMMPS build failed (log: $prefix/build.log)"; }
cmake --install "$build" >"$prefix/install.log" 2>&1 || die "cmake install failed (log: $prefix/install.log)"
libdir=$(host_libdir "$prefix")
mkdir -p "$prefix/python"
cp -r "$src/python/lammps" "$prefix/python/"
check_host "$src" "$libdir"
write_env "$prefix" "$src" "$libdir" "$prefix/bin" "$prefix/python" "$prefix/build"
# smoke test: the host must know the plugin command and the PERI styles
( . "$prefix/env.sh"; echo 'info styles pair' | lmp -nocite -log none 2>&1 | grep -q 'peri/pmb' ) \
  || die "built lmp does not list pair peri/pmb"
rm -rf "$build/CMakeFiles"   # keep the build tree small; headers needed live in the source tree
touch "$prefix/.complete"
log "done: $prefix"
echo "$prefix/env.sh"
