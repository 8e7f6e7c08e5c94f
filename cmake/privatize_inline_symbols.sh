#!/usr/bin/env bash
# privatize_inline_symbols.sh IN.o OUT.o PREFIX
# Renames every weak, unique or local symbol an object defines (its inline
# functions and their statics: Eigen's kernels, std helpers) to PREFIX<name>, so that the
# linker cannot fold them with another object's copies of the same names.
# One x86-64 level's kernels (nn/kernels/isa_kernels_variant.cc, compiled with
# that level's -march) must keep their own AVX-512 / AVX2 / SSE2 instances:
# folded, the SSE2 path could end up running an AVX-512 instance (SIGILL on an
# older CPU) or the other way round. COMDAT groups are keyed by these names,
# so renaming them keeps each copy's groups apart too. Refuses an object that
# would run code at load time (a level the CPU lacks must never execute).
set -euo pipefail
in="$1"; out="$2"; prefix="$3"
if readelf -S --wide "$in" | grep -qE '\.(init_array|ctors|preinit_array)'; then
  echo "privatize_inline_symbols: $in runs code at load time (a static initialiser): not allowed in a kernel level" >&2
  exit 1
fi
syms="$out.syms"
# Local symbols too (GCC's .isra/.constprop clones of those functions keep the
# original names): harmless to rename, and it lets tests/nn/isa_isolation_test
# tell every function of a level by its name.
nm --defined-only "$in" | awk -v p="$prefix" '$2 ~ /^[WVutdbrn]$/ {print $3 " " p $3}' > "$syms"
objcopy --redefine-syms="$syms" "$in" "$out"
# What is left global and not prefixed must be this level's own (namespaced) names.
if nm --defined-only "$out" | awk '$2 ~ /^[WVu]$/' | grep -v " $prefix" >&2; then
  echo "privatize_inline_symbols: weak symbols left in $out" >&2
  exit 1
fi
