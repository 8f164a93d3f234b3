#!/usr/bin/env bash
# Short fuzzing run of every reader with cargo-fuzz (libFuzzer + AddressSanitizer).
# Works on the stable toolchain: RUSTC_BOOTSTRAP=1 lets it accept the -Z sanitizer flags cargo-fuzz passes.
# usage: fuzz/run.sh [seconds per target, default 30]
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-30}"
for t in read_vtk_xml read_legacy_vtk read_stl read_inp; do
  mkdir -p "corpus/$t"
  RUSTC_BOOTSTRAP=1 cargo fuzz run "$t" "corpus/$t" -- -max_total_time="$secs" -max_len=65536 -rss_limit_mb=1024 2>&1 | tail -n 2
done
