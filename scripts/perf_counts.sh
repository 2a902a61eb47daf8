#!/usr/bin/env bash
# Instruction counts of fixed workloads (bench --workload), counted by valgrind's callgrind inside
# sgp_counted_region() only (instrumentation runs from its start to its end; the setup runs uninstrumented): a performance gate that the 10-50 % timing noise of shared machines cannot fool
# (counts repeat to a small fraction of a per cent). Each line: NAME INSTRUCTIONS_PER_RUN.
#
#   scripts/perf_counts.sh [--bench PATH]            print the counts and compare them with the baseline:
#                                                    exit 1 when one grew by more than 5 %, naming it
#   scripts/perf_counts.sh --accept [--bench PATH]   write the counts as the new baseline (commit it with the reason)
#
# Valgrind runs the AVX2 kernels at most (it does not emulate AVX-512): the baseline records its SIMD level and a
# run at another level is compared with nothing. Baseline: test/perf_counts.baseline.
set -eo pipefail
REPO="$(cd "$(dirname "$0")/.." && pwd)"
BASELINE="$REPO/test/perf_counts.baseline"
TOLERANCE_PCT=5
accept=0
bench=""
while [ $# -gt 0 ]; do
  case "$1" in
    --accept) accept=1 ;;
    --bench) bench="${2:?--bench needs a path}"; shift ;;
    *) echo "perf_counts.sh: unknown argument '$1' (expected --accept, --bench PATH)" >&2; exit 2 ;;
  esac
  shift
done
if [ -z "$bench" ]; then
  WS="${SGP_WS:-$(cd "$REPO/.." && pwd)/stereo_ga_pose_ws}"
  bench="$WS/devel/lib/stereo_ga_pose/bench"
fi
[ -x "$bench" ] || { echo "perf_counts.sh: no bench at $bench (build first, or --bench PATH)" >&2; exit 2; }
command -v valgrind >/dev/null || { echo "perf_counts.sh: valgrind is not installed (Debian's valgrind)" >&2; exit 2; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# NAME RUNS: enough runs that each count is millions of instructions, few enough for about a minute in all.
WORKLOADS=("classify 4" "fitness_generation 200" "refine 20" "tracked_frame 20" "cold_frames 1")
level=""
: >"$tmp/counts"
for w in "${WORKLOADS[@]}"; do
  read -r name runs <<<"$w"
  out="$(valgrind --tool=callgrind --instr-atstart=no \
    --callgrind-out-file="$tmp/$name.cg" "$bench" --workload "$name" "$runs" 2>"$tmp/$name.err")" || {
    cat "$tmp/$name.err" >&2
    echo "perf_counts.sh: bench --workload $name failed under valgrind" >&2
    exit 1
  }
  level="$(sed -n 's/^workload: .* at \([a-z0-9]*\)$/\1/p' <<<"$out")"
  total="$(sed -n 's/^totals: *\([0-9]*\).*/\1/p' "$tmp/$name.cg")"
  [ "${total:-0}" -gt 0 ] || { echo "perf_counts.sh: callgrind counted nothing for $name (bench built without valgrind/callgrind.h?)" >&2; exit 1; }
  echo "$name $((total / runs))" | tee -a "$tmp/counts"
done
if [ "$accept" = 1 ]; then
  {
    echo "# scripts/perf_counts.sh --accept: instructions per run of each bench --workload, counted by callgrind"
    echo "simd_level $level"
    cat "$tmp/counts"
  } >"$BASELINE"
  echo "perf_counts.sh: wrote $BASELINE; commit it with the reason for the change"
  exit 0
fi
[ -f "$BASELINE" ] || { echo "perf_counts.sh: no baseline $BASELINE (scripts/perf_counts.sh --accept writes it)" >&2; exit 1; }
base_level="$(awk '$1 == "simd_level" {print $2}' "$BASELINE")"
if [ "$base_level" != "$level" ]; then
  echo "perf_counts.sh: the baseline was counted at $base_level, this machine runs $level under valgrind: not compared"
  exit 0
fi
python3 - "$BASELINE" "$tmp/counts" "$TOLERANCE_PCT" <<'PY'
import sys
def read(path):
    out = {}
    for line in open(path):
        parts = line.split()
        if len(parts) == 2 and not line.startswith("#") and parts[0] != "simd_level":
            out[parts[0]] = int(parts[1])
    return out
base, now, tol = read(sys.argv[1]), read(sys.argv[2]), float(sys.argv[3])
failed = False
for name, count in now.items():
    if name not in base:
        print(f"perf_counts: {name}: {count} instructions, not in the baseline (scripts/perf_counts.sh --accept)")
        continue
    change = 100.0 * (count - base[name]) / base[name]
    verdict = "ok"
    if change > tol:
        verdict, failed = f"GREW by more than {tol:g} %", True
    elif change < -tol:
        verdict = f"shrank by more than {tol:g} %: accept the new baseline (scripts/perf_counts.sh --accept)"
    print(f"perf_counts: {name}: {base[name]} -> {count} instructions per run ({change:+.2f} %) {verdict}")
if failed:
    sys.exit("perf_counts: a count grew past the gate; if the growth is meant, run scripts/perf_counts.sh --accept "
             "and give the reason in the commit")
PY
