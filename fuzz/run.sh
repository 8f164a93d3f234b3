#!/usr/bin/env bash
# Fuzzing with cargo-fuzz (libFuzzer + AddressSanitizer): the four msml-geom readers, the MSML parser + checker and
# the Abaqus/CalculiX deck reader (msml-abaqus).
# Works on the stable toolchain: RUSTC_BOOTSTRAP=1 lets it accept the -Z sanitizer flags cargo-fuzz passes.
#
# Every target starts from a corpus assembled here: our own small files (fuzz/seeds/TARGET/, committed), the shared
# real files (../shared, read in place and copied only into the git-ignored fuzz/corpus/, never committed) and for
# check_msml the repository's scenes and tests/broken files. Each target has a dictionary of its format's keywords
# (fuzz/dict/TARGET.dict).
#
# usage: fuzz/run.sh [SECONDS]                 short run of every target (CI; default 30 s each)
#        fuzz/run.sh --runs N [TARGET…]         long run: N executions of each target (all when none is named)
set -euo pipefail
cd "$(dirname "$0")"
ALL=(read_vtk_xml read_legacy_vtk read_stl read_inp check_msml read_deck)
MAXLEN=65536
shared=../../shared
[ -d "$shared" ] || shared=../shared

seed() { # TARGET: (re)fill corpus/TARGET with the seeds; keeps what earlier runs found
  local t="$1" d="corpus/$1"
  mkdir -p "$d"
  cp -f seeds/"$t"/* "$d"/ 2>/dev/null || true
  # Large real files are cut to the maximum input length: a truncated header and body is a good seed too.
  add() { local f="$1"; [ -f "$f" ] && head -c "$MAXLEN" "$f" > "$d/shared_$(basename "$f")" || true; }
  case "$t" in
    read_vtk_xml) for f in "$shared"/data/mitral/P0067/*.vtp; do add "$f"; done ;;
    read_legacy_vtk) add "$shared/data/mitral/P0067/msml-reference/mvVolumeMesh3D_CGAL.vtk" ;;
    read_inp) for f in "$shared"/data/mitral/P0067/msml-reference/*.inp; do add "$f"; done ;;
    read_stl) ;;
    read_deck) ;; # our own decks only (no shared Abaqus deck exists)
    check_msml)
      for f in "$shared"/msml-format/*.msml.xml; do add "$f"; done
      for f in ../scenes/*.msml.xml ../tests/broken/*.msml.xml; do cp -f "$f" "$d/repo_$(basename "$f")"; done ;;
  esac
}

run() { # TARGET LIBFUZZER-ARGS…
  local t="$1"; shift
  seed "$t"
  RUSTC_BOOTSTRAP=1 cargo fuzz run "$t" "corpus/$t" -- -dict="dict/$t.dict" -max_len="$MAXLEN" \
    -rss_limit_mb=1024 -timeout=10 -print_final_stats=1 "$@"
}

if [ "${1:-}" = "--runs" ]; then
  runs="$2"; shift 2
  targets=("$@"); [ ${#targets[@]} -gt 0 ] || targets=("${ALL[@]}")
  mkdir -p artifacts
  status=0
  for t in "${targets[@]}"; do
    # The full libFuzzer log stays in artifacts/long_TARGET.log; the summary (stats, crash lines) is printed.
    run "$t" -runs="$runs" > "artifacts/long_$t.log" 2>&1 || status=1
    grep -E "^stat::|DONE|Done [0-9]+ runs|SUMMARY|panicked|deadly signal|Test unit written" "artifacts/long_$t.log" || true
  done
  exit "$status"
else
  secs="${1:-30}"
  for t in "${ALL[@]}"; do
    run "$t" -max_total_time="$secs" 2>&1 | tail -n 2
  done
fi
