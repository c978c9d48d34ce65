#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer: builds the plugin and the unit
# tests with -DPERICRACK_SANITIZE=ON into build-asan/ (SANITIZE_BUILD_DIR overrides), runs ctest, then
# the LAMMPS-level pytest suite with the sanitized plugin loaded into the (unsanitized) host LAMMPS,
# the ASan runtime put first into every process with LD_PRELOAD. Every finding is fatal to its
# process (-fno-sanitize-recover), and any report fails the run, also one from a process whose exit
# status a test does not look at (a LAMMPS run that must fail): ASan writes its reports to files in
# build-asan/sanitizer-logs/, and any file there is a failure. UBSan next to ASan ignores log_path
# (GCC 12) and writes to stderr: pytest runs with --capture=sys, so reports from inside the pytest
# process reach its output, which is searched for them; a LAMMPS child that hits UB exits 1, which
# fails its test.
# Extra arguments go to pytest (e.g. -k precut). Prints the time it took.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SANITIZE_BUILD_DIR:-$root/build-asan}
t0=$(date +%s)
env_sh=$(BUILD_DIR="$build" PERICRACK_CMAKE_ARGS="-DPERICRACK_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo" \
         bash "$root/tools/build.sh" | tail -n 1)
# shellcheck disable=SC1090
. "$env_sh"
plugin="$build/pericrackplugin.so"
# the runtimes the plugin was linked with (the compiler's own), ASan first
runtime() { ldd "$plugin" | awk -v lib="$1" '$1 ~ "^"lib"\\.so" {print $3}'; }
libasan=$(runtime libasan)
libubsan=$(runtime libubsan)
[ -f "$libasan" ] || { echo "sanitize.sh: $plugin is not linked with libasan (ldd: '$libasan')" >&2; exit 1; }
logs="$build/sanitizer-logs"
rm -rf "$logs"
mkdir -p "$logs"
# leaks: Python, Open MPI and LAMMPS' own exit paths leak by design, so leak checking is off
export ASAN_OPTIONS="detect_leaks=0:halt_on_error=1:abort_on_error=0:log_path=$logs/asan"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:log_path=$logs/ubsan"
export OMP_NUM_THREADS=1
t1=$(date +%s)
echo "sanitize: build $((t1 - t0)) s; ctest" >&2
rc=0
ctest --test-dir "$build" --output-on-failure || rc=$?
t2=$(date +%s)
echo "sanitize: ctest $((t2 - t1)) s (rc $rc); pytest with LD_PRELOAD=$libasan${libubsan:+ $libubsan}" >&2
set +e
PERICRACK_PLUGIN="$plugin" LD_PRELOAD="$libasan${libubsan:+ $libubsan}" \
  /usr/bin/python3 -m pytest "$root/tests/python" -q -W ignore::RuntimeWarning -p no:cacheprovider \
  --capture=sys "$@" 2>&1 | tee "$build/pytest.out"
prc=${PIPESTATUS[0]}
set -e
[ "$prc" = 5 ] && prc=0      # no test collected (a -k that matches nothing): not a failure
t3=$(date +%s)
echo "sanitize: pytest $((t3 - t2)) s (rc $prc)" >&2
[ "$rc" = 0 ] && rc=$prc
if [ -n "$(ls -A "$logs")" ]; then
  echo "sanitize: sanitizer reports in $logs:" >&2
  for f in "$logs"/*; do echo "== $f" >&2; head -n 60 "$f" >&2; done
  rc=1
fi
if grep -n -E 'runtime error:|Sanitizer' "$build/pytest.out" >&2; then
  echo "sanitize: sanitizer reports in the pytest output ($build/pytest.out)" >&2
  rc=1
fi
echo "sanitize: $([ "$rc" = 0 ] && echo clean || echo FAILED) in $((t3 - t0)) s (build $((t1 - t0)) s, ctest $((t2 - t1)) s, pytest $((t3 - t2)) s)"
exit "$rc"
