#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang, ASan + UBSan) in build/fuzz and runs each for
# SECONDS (default 60). Usage: scripts/fuzz.sh [SECONDS] [TARGET...]
# Targets: fuzz_mesh_stl fuzz_mesh_obj fuzz_mesh_ply fuzz_mesh_off fuzz_job fuzz_sweep
# fuzz_expression.
# Corpora grow in build/fuzz/corpus/<target>; crashes land in build/fuzz/artifacts/<target>/.
# Exit status: 0 when no target found anything, 1 otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
seconds=${1:-60}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(fuzz_mesh_stl fuzz_mesh_obj fuzz_mesh_ply fuzz_mesh_off fuzz_job fuzz_sweep
           fuzz_expression)
fi
build=${VGRADE_FUZZ_BUILD_DIR:-$root/build/fuzz}
jobs=${VGRADE_FUZZ_JOBS:-2}

if ! command -v clang++-14 >/dev/null && ! command -v clang++ >/dev/null; then
  echo "fuzz.sh: clang is missing (apt-get install clang-14 libclang-rt-14-dev)" >&2
  exit 2
fi
cxx=$(command -v clang++-14 || command -v clang++)

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DVGRADE_BUILD_FUZZERS=ON -DVGRADE_BUILD_TESTS=OFF -DVGRADE_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j "$jobs" --target "${targets[@]}"

seed() {  # seed TARGET: copies the matching inputs of the repository into its corpus once
  local t=$1 dir=$build/corpus/$1
  mkdir -p "$dir" "$build/artifacts/$t"
  [ -n "$(ls -A "$dir")" ] && return 0
  case $t in
    fuzz_mesh_*)
      local ext=${t#fuzz_mesh_}
      find tests/bad_inputs examples -name "*.$ext" -size -64k -exec cp {} "$dir/" \; || true
      if [ -d ../shared/models ]; then
        find ../shared/models -name "*.$ext" -size -64k -exec cp {} "$dir/" \; || true
      fi ;;
    fuzz_job) find tests/bad_inputs/jobs examples -name "*.json" -size -64k -exec cp {} "$dir/" \; ;;
    fuzz_sweep) find examples tests -name "sweep*.json" -size -64k -exec cp {} "$dir/" \; ;;
    fuzz_expression) cp fuzz/seeds/expression/* "$dir/" ;;
  esac
  [ -n "$(ls -A "$dir")" ] || printf 'x' >"$dir/seed"
}

status=0
summary=()
for t in "${targets[@]}"; do
  seed "$t"
  extra=()
  case $t in fuzz_job | fuzz_sweep) extra+=(-dict="$root/fuzz/job.dict") ;; esac
  log=$build/artifacts/$t/last_run.log
  echo "== $t for ${seconds}s"
  set +e
  "$build/fuzz/$t" "$build/corpus/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$build/artifacts/$t/" "${extra[@]}" \
    >"$log" 2>&1
  rc=$?
  set -e
  runs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}' | tail -1 || true)
  found=$(find "$build/artifacts/$t" -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' \
            -o -name 'oom-*' | wc -l)
  summary+=("$t: ${runs:-?} executions, exit $rc, $found artifact(s) in $build/artifacts/$t")
  if [ $rc -ne 0 ] || [ "$found" -ne 0 ]; then status=1; tail -40 "$log"; fi
done
printf '%s\n' "${summary[@]}"
exit $status
