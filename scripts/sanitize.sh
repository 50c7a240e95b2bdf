#!/usr/bin/env bash
# The safety-net jobs, each in its own build folder (clang, -O1, assertions on):
#   sanitize.sh asan DIR JOBS      the whole suite under ASan + UBSan (leak check on), and every
#                                  fuzz target once over its corpus and regression inputs
#   sanitize.sh tsan DIR JOBS      the threaded suites under TSan
#   sanitize.sh fuzz DIR SECONDS   each fuzz_<parser> for SECONDS (built in the asan folder)
# A job fails on a failed test or on any sanitizer report, also one from a process whose exit
# status a test does not look at: reports are written to DIR/sanitizer-reports and checked after.
set -euo pipefail
cd "$(dirname "$0")/.."
kind=$1
dir=$(realpath -m "$2")
arg=${3:-$(nproc)}
src=$PWD
supp=$src/tests/sanitizers
reports=$dir/sanitizer-reports

configure() {  # sanitizers, fuzz (no benchmarks: none runs here)
  cmake -S . -B "$dir" -DOMNIDP_BENCH=OFF \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
    -DCMAKE_C_FLAGS_DEBUG="-O1 -gline-tables-only" -DCMAKE_CXX_FLAGS_DEBUG="-O1 -gline-tables-only" \
    -DOMNIDP_SANITIZE="$1" -DOMNIDP_FUZZ="$2" >/dev/null
}

check_reports() {
  local found
  found=$(find "$reports" -type f -size +0 2>/dev/null | sort)
  if [ -n "$found" ]; then
    echo "sanitize: $(echo "$found" | wc -l) sanitizer report(s):"
    for f in $found; do echo "=== $f"; head -60 "$f"; done
    return 1
  fi
  echo "sanitize: no sanitizer reports"
}

export ASAN_SYMBOLIZER_PATH=/usr/bin/llvm-symbolizer
export OMNIDP_SANITIZED=1  # tests judge rates of the real-time loop in the normal build only
# new_delete_type_mismatch=0: Fast DDS 2.9.1 (Debian's libfastrtps.so.2.9) allocates an object in
# StatisticsReaderImpl::StatisticsReaderImpl() and frees it with a smaller sized delete in
# RTPSReader::~RTPSReader() — both inside the library, on every DataReader deleted. ASan cannot
# suppress this check by library or stack, so it is off; our own code has GCC's and clang's
# -Wmismatched-new-delete, and every other ASan check stays on.
# log_exe_name=1: each report file is named after the program that wrote it.
asan_common="halt_on_error=1:detect_leaks=1:new_delete_type_mismatch=0:log_exe_name=1"
case $kind in
  asan)
    configure address,undefined ON
    cmake --build "$dir" -j "$arg"
    rm -rf "$reports" && mkdir -p "$reports"
    export ASAN_OPTIONS="$asan_common:detect_stack_use_after_return=1:strict_string_checks=1:check_initialization_order=1:log_path=$reports/asan"
    export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:log_exe_name=1:log_path=$reports/ubsan"
    export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
    status=0
    failed=()
    : >"$dir/ctest-output.log"
    run_ctest() {
      if ! (cd "$dir" && ctest --output-on-failure "$@") 2>&1 | tee -a "$dir/ctest-output.log"; then
        status=1
        mapfile -t -O "${#failed[@]}" failed < <(cut -d: -f2- "$dir/Testing/Temporary/LastTestsFailed.log")
      fi
    }
    # The real-time end-to-end runs (label realtime) one at a time after the rest.
    run_ctest -j "$arg" -LE realtime
    run_ctest -j 1 -L realtime
    # LeakSanitizer's own stop-the-world tracer sometimes crashes at a process's exit ("Tracer
    # caught signal 11", google/sanitizers#1353): the process exits 1 without a leak check, and
    # there is nothing of ours in the report. And two tests that close the loop on the simulator
    # through replay::run_targets have each hung once under ASan (Replay.StaleStateAbortsHolds-
    # AndHandsBack, PolicyRunner.ClosesTheLoopOnTheSimulator: ctest timeout; both pass in seconds
    # when run again): an open defect, said in the log. Only when every report is a tracer crash
    # (or there is none), and no more tests failed than tracer crashes plus timeouts, are the
    # failed tests run once more, one at a time; any failure or report of the rerun fails the job.
    mapfile -t timeouts < <(grep -oE 'Test +#[0-9]+: [^ ]+ \.+\*\*\*Timeout' "$dir/ctest-output.log" |
      sed -E 's/Test +#[0-9]+: ([^ ]+) .*/\1/')
    if [ "${#timeouts[@]}" -gt 0 ]; then echo "sanitize: timed out (hung): ${timeouts[*]}"; fi
    # LeakSanitizer's tracer also sometimes cannot read a thread's registers while it stops the world
    # ("Unable to get registers from thread N"): a warning of the tracer, with nothing of ours in
    # it; a leak it causes would still be reported as one. A report of only such lines is moved
    # aside and listed; any other line keeps it a report. With log_exe_name the line reads
    # "==program==pid==Unable ...", without it "==pid==Unable ...".
    while IFS= read -r f; do
      if ! grep -qvE '^==([^=]+==)?[0-9]+==Unable to get registers from thread [0-9]+\.$' "$f"; then
        echo "sanitize: LeakSanitizer's tracer could not read a thread's registers ($f):"
        cat "$f"
        mkdir -p "$dir/lsan-tracer-warnings" && mv "$f" "$dir/lsan-tracer-warnings/"
      fi
    done < <(find "$reports" -type f -size +0 2>/dev/null | sort)
    tracer_only=1 crashes=()
    while IFS= read -r f; do
      if grep -q "Tracer caught signal" "$f" && grep -q "LeakSanitizer has encountered a fatal error" "$f" &&
        ! grep -qE "ERROR: (AddressSanitizer|LeakSanitizer: detected)|runtime error|SUMMARY" "$f"; then
        crashes+=("$f")
      else
        tracer_only=0
      fi
    done < <(find "$reports" -type f -size +0 2>/dev/null | sort)
    if [ "${#crashes[@]}" -gt 0 ] && [ $tracer_only = 1 ]; then
      echo "sanitize: LeakSanitizer's tracer crashed in ${#crashes[@]} process(es) (no leak check ran there):"
      for f in "${crashes[@]}"; do echo "=== $f"; head -5 "$f"; done
      mkdir -p "$dir/lsan-tracer-crashes" && mv "${crashes[@]}" "$dir/lsan-tracer-crashes/"
    fi
    if [ $tracer_only = 1 ] && [ "${#failed[@]}" -gt 0 ]; then
      if [ "${#failed[@]}" -gt $((${#crashes[@]} + ${#timeouts[@]})) ]; then
        echo "sanitize: ${#failed[@]} tests failed, more than the tracer crashes and timeouts: no rerun"
      else
        echo "sanitize: running the ${#failed[@]} failed test(s) once more: ${failed[*]}"
        regex="^($(printf '%s\n' "${failed[@]}" | sed 's/[][\\.^$*+?(){}|]/\\&/g' | paste -sd '|'))\$"
        status=0
        (cd "$dir" && ctest --output-on-failure -j 1 -R "$regex") || status=1
      fi
    fi
    check_reports || status=1
    exit $status
    ;;
  tsan)
    configure thread OFF
    cmake --build "$dir" -j "$arg" --target omnidp test_recorder test_session test_robot test_replay test_lidar \
      test_sim test_policy_runner test_recorder_sink test_view omnidp_h5zstd cyclone_peer episode_fixture
    rm -rf "$reports" && mkdir -p "$reports"
    export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp:log_path=$reports/tsan"
    status=0
    # One at a time: TSan slows every thread 5-15x, and these suites run the real-time loop.
    (cd "$dir" && ctest --output-on-failure -j 1 -R \
      '^(Recorder|RecorderSink|UnitreeExamples|TeleopSession|RobotLink|DdsWire|LocoClient|LinkCheck|CycloneInterop|Replay|LivoxUdpSource|SimRunner|PolicyRunner|OperatorView)\.|^inference\.tiny_policy$|^apps\.(webxr|record)$|^converters\.export$|^inference\.train_infer$') \
      || status=1
    check_reports || status=1
    exit $status
    ;;
  fuzz)
    seconds=$arg
    configure address,undefined ON
    targets=$(sed -n 's/^omnidp_fuzz_target(\(fuzz_[a-z0-9_]*\).*/\1/p' tests/fuzz/CMakeLists.txt)
    # shellcheck disable=SC2086
    cmake --build "$dir" -j "$(nproc)" --target $targets
    rm -rf "$reports" && mkdir -p "$reports"
    export ASAN_OPTIONS="$asan_common:log_path=$reports/asan"
    export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:log_path=$reports/ubsan"
    export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
    status=0
    printf '%-28s %10s %8s %s\n' target executions exec/s result
    for t in $targets; do
      work=$dir/fuzz-work/$t
      rm -rf "$work" && mkdir -p "$work/corpus" "$work/artifacts"
      cp -r tests/fuzz/corpus/$t/. "$work/corpus/"
      inputs=("$work/corpus")
      [ -d tests/fuzz/regressions/$t ] && inputs+=("tests/fuzz/regressions/$t")
      set +e
      "$dir/tests/fuzz/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="$work/artifacts/" "${inputs[@]}" >"$work/log.txt" 2>&1
      rc=$?
      set -e
      execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/log.txt" | tail -1)
      speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$work/log.txt" | tail -1)
      if [ $rc -ne 0 ] || [ -n "$(ls -A "$work/artifacts")" ]; then
        status=1
        printf '%-28s %10s %8s %s\n' "$t" "${execs:-?}" "${speed:-?}" "FAILED (rc $rc): $work"
        grep -E "ERROR|SUMMARY|fuzz check failed|Test unit written" "$work/log.txt" | head -8
      else
        printf '%-28s %10s %8s %s\n' "$t" "${execs:-?}" "${speed:-?}" ok
      fi
    done
    check_reports || status=1
    exit $status
    ;;
  *) echo "usage: sanitize.sh asan|tsan DIR [JOBS] | fuzz DIR SECONDS" >&2; exit 2 ;;
esac
