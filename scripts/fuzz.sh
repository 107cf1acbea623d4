#!/usr/bin/env bash
# Builds the libFuzzer harnesses (preset `fuzz`: clang, ASan + UBSan, into build/fuzz) and runs
# each one from its committed seeds, then prints a table: harness, executions, wall time,
# crashes. A crash, leak or sanitizer report stops that harness, saves the input under
# build/fuzz/findings/<harness>/ and makes the script exit 1.
#   bash scripts/fuzz.sh                     # every harness, 10 s each (the CI smoke run)
#   bash scripts/fuzz.sh --seconds 1800 --runs 1000000 [harness...]
# New inputs the fuzzer finds interesting go to build/fuzz/corpus/<harness>/, never into the
# repository; copy a finding into tests/fuzz/regressions/<harness>/ once it is fixed.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=10
runs=-1
harnesses=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) harnesses+=("$1"); shift ;;
  esac
done

bash scripts/install_deps.sh
if ! command -v clang++ >/dev/null || ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  echo "fuzz.sh: installing clang and libFuzzer (clang, libclang-rt-dev)"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends clang libclang-rt-dev
fi
start=$(date +%s)
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$(nproc)"
echo "fuzz.sh: harnesses built in $(( $(date +%s) - start )) s"

out=build/fuzz
if [ ${#harnesses[@]} -eq 0 ]; then
  for src in tests/fuzz/*_fuzzer.cpp; do harnesses+=("$(basename "$src" .cpp)"); done
fi
# Leaks are findings; the sanitizers stop at the first report.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
status=0
rows=()
for h in "${harnesses[@]}"; do
  work="$out/corpus/$h" findings="$out/findings/$h"
  mkdir -p "$work" "$findings"
  dict=(); [ -f "tests/fuzz/dict/$h.dict" ] && dict=(-dict="tests/fuzz/dict/$h.dict")
  log="$out/$h.log"
  t0=$(date +%s%N)
  rc=0
  "$out/bin/$h" "$work" "tests/fuzz/corpus/$h" "${dict[@]}" -max_total_time="$seconds" -runs="$runs" \
    -rss_limit_mb=2048 -timeout=10 -max_len=65536 -print_final_stats=1 -artifact_prefix="$findings/" >"$log" 2>&1 || rc=$?
  wall_ms=$(( ($(date +%s%N) - t0) / 1000000 ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  crashes=$(find "$findings" -type f | wc -l)
  if [ "$rc" -ne 0 ] || [ "$crashes" -ne 0 ]; then
    status=1
    echo "fuzz.sh: $h FAILED (exit $rc); last lines of $log:" >&2
    tail -30 "$log" >&2
  fi
  rows+=("$(printf '%-28s %12s %7d.%01d %8s' "$h" "$execs" $((wall_ms / 1000)) $((wall_ms % 1000 / 100)) "$crashes")")
done
printf '%-28s %12s %9s %8s\n' harness executions wall_s crashes
for r in "${rows[@]}"; do echo "$r"; done
echo "fuzz.sh: ${#harnesses[@]} harnesses, ${seconds} s or ${runs} runs each (-1: no limit), total $(( $(date +%s) - start )) s; logs in $out/"
exit $status
