#!/usr/bin/env bash
# Runs every libFuzzer target (fuzz_*) found in BUILD_DIR for SECONDS each, FUZZ_JOBS at a time.
#   tests/fuzz/run_fuzzers.sh BUILD_DIR SECONDS
# Target fuzz_<name> starts from a temporary copy of tests/fuzz/corpus/<name>/ (the committed
# corpus is never written) with tests/fuzz/<name>.dict when present. Any crash, sanitizer
# report, broken invariant (__builtin_trap), uncaught exception, leak, timeout or out-of-memory
# is a finding: its input is kept in BUILD_DIR/fuzz-findings/<name>/ and the script exits 1.
# Prints one line per target (executions, exec/s, corpus growth) and then
# `fuzzers=<N> findings=<M> executions=<total>`.
# Environment: FUZZ_ARGS adds libFuzzer options to every run (e.g. FUZZ_ARGS=-max_len=65536);
# FUZZ_JOBS is how many targets run at once (default: the number of cores). Each libFuzzer process
# is single-threaded and gets SECONDS of its own, so with one process per core every target keeps
# its full time and rate; the lines are printed in target order once all have finished.
set -euo pipefail

if [ $# -ne 2 ] || ! [[ $2 =~ ^[0-9]+$ ]] || [ "$2" -lt 1 ]; then
  echo "usage: $0 BUILD_DIR SECONDS" >&2
  exit 2
fi
build_dir=$1
seconds=$2
here=$(cd "$(dirname "$0")" && pwd)
[ -d "$build_dir" ] || { echo "run_fuzzers: no build directory $build_dir" >&2; exit 2; }
build_dir=$(cd "$build_dir" && pwd)

mapfile -t binaries < <(find "$build_dir" -type f -name 'fuzz_*' -perm -u+x ! -name '*.*' | sort)
if [ ${#binaries[@]} -eq 0 ]; then
  echo "run_fuzzers: no fuzz_* binary in $build_dir (configure with -DOFFROAD_BUILD_FUZZERS=ON and clang++)" >&2
  echo "fuzzers=0 findings=0"
  exit 1
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
jobs=${FUZZ_JOBS:-$(nproc 2>/dev/null || echo 1)}
if ! [[ $jobs =~ ^[0-9]+$ ]] || [ "$jobs" -lt 1 ]; then
  echo "run_fuzzers: FUZZ_JOBS must be a positive integer" >&2
  exit 2
fi

# fuzz_one BINARY: one target for SECONDS from its seeds; writes its report line to
# $work/<name>/line and, as "<findings> <executions>", its counts to $work/<name>/counts.
fuzz_one() {
  local binary=$1 target name corpus artifacts seeds log status runs secs found keep corpus_now rate
  local options
  target=$(basename "$binary")
  name=${target#fuzz_}
  corpus="$work/$name/corpus"
  artifacts="$work/$name/artifacts"
  mkdir -p "$corpus" "$artifacts"
  seeds=0
  if [ -d "$here/corpus/$name" ]; then
    cp -R "$here/corpus/$name/." "$corpus/"
    seeds=$(find "$corpus" -type f | wc -l)
  fi
  options=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
    -artifact_prefix="$artifacts/")
  [ -f "$here/$name.dict" ] && options+=(-dict="$here/$name.dict")
  log="$work/$name/log.txt"
  status=0
  # shellcheck disable=SC2086
  ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1} UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1} \
    "$binary" "${options[@]}" ${FUZZ_ARGS:-} "$corpus" >"$log" 2>&1 || status=$?
  runs=$(sed -n 's/^Done \([0-9]*\) runs in \([0-9]*\) second.*/\1/p' "$log" | tail -n 1)
  secs=$(sed -n 's/^Done \([0-9]*\) runs in \([0-9]*\) second.*/\2/p' "$log" | tail -n 1)
  found=$(find "$artifacts" -type f | wc -l)
  if [ "$status" -ne 0 ] || [ "$found" -ne 0 ] || [ -z "$runs" ]; then
    keep="$build_dir/fuzz-findings/$name"
    mkdir -p "$keep"
    cp -R "$artifacts/." "$keep/" 2>/dev/null || true
    cp "$log" "$keep/log.txt"
    {
      echo "FINDING $target: exit status $status, $found input(s) kept in $keep (log: $keep/log.txt)"
      grep -E 'ERROR: |SUMMARY: |fuzz invariant violated|runtime error|deadly signal|uncaught exception' "$log" |
        head -n 8 | sed 's/^/    /' || true
    } >"$work/$name/line"
    echo "$((found > 0 ? found : 1)) 0" >"$work/$name/counts"
  else
    corpus_now=$(find "$corpus" -type f | wc -l)
    rate=$((runs / (secs > 0 ? secs : 1)))
    echo "ok $target: $runs runs in ${secs}s ($rate exec/s), corpus $seeds -> $corpus_now inputs" >"$work/$name/line"
    echo "0 $runs" >"$work/$name/counts"
  fi
}

running=0
for binary in "${binaries[@]}"; do
  if [ "$running" -ge "$jobs" ]; then
    wait -n || true
    running=$((running - 1))
  fi
  fuzz_one "$binary" &
  running=$((running + 1))
done
wait

fuzzers=0
findings=0
executions=0
for binary in "${binaries[@]}"; do
  name=$(basename "$binary")
  name=${name#fuzz_}
  fuzzers=$((fuzzers + 1))
  if [ -f "$work/$name/counts" ]; then
    read -r found runs <"$work/$name/counts"
    cat "$work/$name/line"
  else
    found=1 runs=0
    echo "FINDING fuzz_$name: the runner itself failed (no result)"
  fi
  findings=$((findings + found))
  executions=$((executions + runs))
done
echo "fuzzers=$fuzzers findings=$findings executions=$executions"
[ "$findings" -eq 0 ]
