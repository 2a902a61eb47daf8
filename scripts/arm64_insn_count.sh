#!/usr/bin/env bash
# Instructions the arm64 kernels execute, counted under qemu-aarch64 (emulated time means nothing for a board;
# instruction counts do): `bench --probe KERNEL LEVEL N` runs N classifications of a 640x480 frame or N paper
# generations at one SIMD level, with qemu logging every translated block (-d in_asm) and every execution of one
# (-d exec,nochain) inside the package's core and CPU-backend libraries only (-dfilter: their code, from
# `bench --probe-ranges`). The executed blocks' instructions are summed; a run with N = 0 (the same setup, no
# kernel) is subtracted. Prints per-kernel counts for neon and scalar, their ratio, and an A53 estimate.
# Usage: arm64_insn_count.sh BUILD_ARM64 ROOT. Called by test_arm64.sh.
set -eo pipefail
BUILD="${1:?usage: arm64_insn_count.sh BUILD_ARM64 ROOT}"
ROOT="${2:?usage: arm64_insn_count.sh BUILD_ARM64 ROOT}"
BENCH="$BUILD/lib/stereo_ga_pose/bench"
QEMU=(qemu-aarch64 -L "$ROOT")
ranges="$("${QEMU[@]}" "$BENCH" --probe-ranges | paste -sd, -)"
[ -n "$ranges" ] || { echo "!! arm64_insn_count.sh: bench --probe-ranges found no library code" >&2; exit 1; }
log="$(mktemp -d)"
trap 'rm -rf "$log"' EXIT
count() {  # kernel level n -> instructions executed inside the libraries
  "${QEMU[@]}" -d in_asm,exec,nochain -dfilter "$ranges" -D "$log/q.log" "$BENCH" --probe "$1" "$2" "$3" >/dev/null
  python3 - "$log/q.log" <<'PY'
import re, sys
size, total, start, n, block = {}, 0, None, 0, False
trace = re.compile(r"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/")
with open(sys.argv[1], errors="replace") as f:
    for line in f:
        if line.startswith("IN:"):
            block, start, n = True, None, 0
        elif block and line.startswith("0x"):
            if start is None:
                start = int(line.split(":", 1)[0], 16)
            n += 1
        elif block and not line.strip():
            if start is not None:
                size[start] = n
            block = False
        elif line.startswith("Trace"):
            m = trace.match(line)
            if m:
                total += size.get(int(m.group(1), 16), 0)
print(total)
PY
  rm -f "$log/q.log"
}
per() {  # kernel level n units -> instructions per unit
  local base with
  base="$(count "$1" "$2" 0)"
  with="$(count "$1" "$2" "$3")"
  python3 -c "print(f'{($with - $base) / ($3 * $4):.2f}')"
}
c_neon="$(per classify neon 1 307200)"
c_scalar="$(per classify scalar 1 307200)"
f_neon="$(per fitness neon 10 1)"
f_scalar="$(per fitness scalar 10 1)"
# The A53 is in-order and dual-issue: at best 2 instructions a cycle, about 1 on this kind of code (loads,
# dependent NEON operations, divisions). The estimate takes 1 per cycle at the ZCU104's 1.2 GHz: an estimate,
# not a measurement.
python3 - "$c_neon" "$c_scalar" "$f_neon" "$f_scalar" <<'PY'
import sys
c_neon, c_scalar, f_neon, f_scalar = map(float, sys.argv[1:])
ghz = 1.2
print(f"arm64_insn_per_pixel_classify_neon: {c_neon:.2f}")
print(f"arm64_insn_per_pixel_classify_scalar: {c_scalar:.2f}")
print(f"arm64_classify_scalar_over_neon_insn: {c_scalar / c_neon:.2f}")
print(f"arm64_insn_per_generation_paper_neon: {f_neon:.0f}")
print(f"arm64_insn_per_generation_paper_scalar: {f_scalar:.0f}")
print(f"arm64_fitness_scalar_over_neon_insn: {f_scalar / f_neon:.2f}")
print(f"a53_estimate_classify_ms_640x480_neon: {c_neon * 307200 / ghz / 1e6:.2f}")
print(f"a53_estimate_fitness_us_per_generation_paper_neon: {f_neon / ghz / 1e3:.1f}")
print("a53_estimate_basis: 1 instruction per cycle at 1.2 GHz, one core (an estimate from qemu instruction counts, not a board measurement)")
PY
