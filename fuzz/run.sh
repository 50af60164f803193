#!/usr/bin/env bash
# Fuzz radnav (docs/FUZZING.md): build the coverage-guided parser targets (libFuzzer on
# the stable toolchain), run each for a bounded budget from the seed corpus, then stream
# generated lines through every JSON-lines command of a radnav binary. Prints the number
# of inputs run per target; exits non-zero on any finding.
#
#   fuzz/run.sh                                 # 100 000 inputs per parser target (CI: 20 000)
#   FUZZ_RUNS=0 FUZZ_TIME=1800 fuzz/run.sh      # the longer local run: 30 min per target
#
# Environment (defaults in brackets):
#   FUZZ_RUNS     inputs per parser target, 0 for no bound [100000]
#   FUZZ_TIME     seconds per parser target, 0 for no bound [0]
#   FUZZ_SEED     libFuzzer's and the JSON-lines generator's seed [1]
#   FUZZ_TARGETS  parser targets to run [all six]
#   JSONL_LINES   lines per radnav process [10000]
#   JSONL_SPAWNS  processes per JSON-lines command [2]
#   RADNAV        the radnav binary for the JSON-lines driver [builds target/debug/radnav]
#   FUZZ_SKIP     "jsonl" or "parsers" to leave that half out []
set -euo pipefail
caller=$(pwd)
cd "$(dirname "$0")"
here=$(pwd)

runs=${FUZZ_RUNS:-100000}
time_s=${FUZZ_TIME:-0}
seed=${FUZZ_SEED:-1}
targets=${FUZZ_TARGETS:-"lander_scenario transit_scenario heightmap elements echoes partial"}
skip=${FUZZ_SKIP:-}
status=0

if [ "$skip" != "parsers" ]; then
  host=$(rustc -vV | sed -n 's/^host: //p')
  # SanitizerCoverage through stable rustc flags; an explicit --target keeps them off
  # build scripts and proc macros. `--cfg fuzzing` as cargo-fuzz sets it.
  export RUSTFLAGS="-Cpasses=sancov-module \
    -Cllvm-args=-sanitizer-coverage-level=4 \
    -Cllvm-args=-sanitizer-coverage-inline-8bit-counters \
    -Cllvm-args=-sanitizer-coverage-pc-table \
    -Cllvm-args=-sanitizer-coverage-trace-compares \
    --cfg fuzzing"
  bins=()
  for t in $targets; do bins+=(--bin "$t"); done
  echo "fuzz: building the instrumented targets ($host)"
  t0=$(date +%s)
  cargo build --quiet --release --features libfuzzer --target "$host" "${bins[@]}"
  echo "fuzz: built in $(( $(date +%s) - t0 )) s"
  unset RUSTFLAGS
  mkdir -p artifacts
  total=0
  summary=""
  for t in $targets; do
    bin="target/$host/release/$t"
    work="corpus-run/$t"
    mkdir -p "$work"
    log="artifacts/$t.log"
    [ "$runs" = 0 ] && r=-1 || r=$runs
    set +e
    "$bin" "$work" "corpus/$t" \
      -dict="dict/$t.dict" -runs="$r" -max_total_time="$time_s" -seed="$seed" \
      -timeout=10 -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 \
      -artifact_prefix="artifacts/$t-" >"$log" 2>&1
    rc=$?
    set -e
    n=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1 || true)
    secs=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1 || true)
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2 || true)
    n=${n:-0}
    total=$((total + n))
    if [ $rc -eq 0 ]; then
      line="fuzz $t: $n inputs in ${secs:-?} s, coverage ${cov:-?} edges, nothing found"
    else
      status=1
      art=$(grep -o "artifacts/$t-[a-z]*-[0-9a-f]*" "$log" | tail -1 || true)
      line="fuzz $t: FOUND after $n inputs (exit $rc): ${art:-see $log}; replay: $here/$bin ${art:-FILE}"
      grep -m1 -B2 -A12 "panicked at\|ERROR: libFuzzer" "$log" || tail -20 "$log" || true
    fi
    echo "$line"
    summary+="$line"$'\n'
  done
  echo "fuzz: $total parser inputs in all"
fi

if [ "$skip" != "jsonl" ]; then
  radnav=${RADNAV:-}
  case "$radnav" in
    "" | /*) ;;
    *) radnav="$caller/$radnav" ;;
  esac
  if [ -z "$radnav" ]; then
    (cd .. && cargo build --quiet -p radnav-cli)
    radnav=../target/debug/radnav
  fi
  (cd jsonl && cargo build --quiet --release)
  set +e
  jsonl/target/release/jsonl-fuzz --radnav "$radnav" --seed "$seed" \
    --lines "${JSONL_LINES:-10000}" --spawns "${JSONL_SPAWNS:-2}" --findings findings
  rc=$?
  set -e
  [ $rc -eq 0 ] || status=1
fi

if [ -n "${summary:-}" ]; then
  printf '%s' "$summary"
fi
exit $status
