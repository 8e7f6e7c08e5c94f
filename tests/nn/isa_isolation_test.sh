#!/usr/bin/env bash
# isa_isolation_test.sh BINARY...: in a portable build, only the kernels compiled
# for x86-64-v2/v3/v4 (nn/isa_kernels.h) may hold instructions beyond SSE2:
# every function with an AVX register (ymm, zmm) must be a v3/v4 kernel's
# (its namespace isa_x86_64_v3/v4, or its inline code renamed ddpgfd_isa_...),
# every one with SSE4.1/4.2 instructions a v2-or-wider one. Fails where the
# linker folded a wide level's inline copy into the code every CPU runs
# (what cmake/privatize_inline_symbols.sh prevents) -- a SIGILL on an older CPU.
set -euo pipefail
for bin in "$@"; do
echo "$bin:"
# Mangled names: a level's own functions are in namespace isa_x86_64_vN, its
# inline and local code prefixed ddpgfd_isa_x86_64_vN_.
report="$(objdump -d --no-show-raw-insn "$bin" | awk '
  /^[0-9a-f]+ <.*>:$/ { fn = $0; sub(/^[0-9a-f]+ </, "", fn); sub(/>:$/, "", fn); next }
  /%[yz]mm[0-9]/ { if (!(fn in avx)) avx[fn] = $0; next }
  /\t(ptest|pblendvb|blendvp[sd]|roundp[sd]|rounds[sd]|pmins[db]|pmaxs[db]|pminu[dw]|pmaxu[dw]|pmulld|insertps|dpp[sd]|pextr[bdq]|pinsr[bdq]|pcmpeqq|pcmpgtq|packusdw|pmovsx|pmovzx|popcnt|crc32)[a-z]* / {
    if (!(fn in sse4)) sse4[fn] = $0
  }
  END {
    for (f in avx) if (f !~ /isa_x86_64_v[34]/) print "AVX outside the v3/v4 kernels: " f " :" avx[f]
    for (f in sse4) if (f !~ /isa_x86_64_v[234]/) print "SSE4 outside the v2-v4 kernels: " f " :" sse4[f]
    n = 0; for (f in avx) n++
    print "checked: " n " function(s) with AVX registers"
  }')"
echo "$report"
if grep -q "outside" <<<"$report"; then exit 1; fi
# Not vacuous: the v4 kernels are in the binary and use AVX-512.
grep -q "checked: [1-9]" <<<"$report" || { echo "no AVX code at all: are the v3/v4 kernels linked in?"; exit 1; }
done
