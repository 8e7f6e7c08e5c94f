#!/usr/bin/env python3
"""Generates C++ support code from the project's .lcm files (run by CMake at build time).

lcm-gen 1.3.1 decoders trust the length fields of what they decode (see
shared/facts/platform.md): a corrupted array length overflows an `int` size check
and the decoder reads past the buffer. This script reads the same .lcm files as
lcm-gen and writes, per type:

  message_checks.h  CheckEncoded<T>(bytes, size): walks an encoded message with
                    64-bit bounds checks on every length field, before lcm-gen's
                    decode() may run on it.
  message_fill.h    FillRandom(T&, rng): a populated message for tests.
  message_list.h    AllMessageTypes (every top-level message) and a
                    fingerprint -> type-name lookup.

Only the parts of the LCM grammar the project uses are accepted (1-D arrays);
anything else fails the build with a message naming the file and field.
"""
import argparse
import re
import sys
from pathlib import Path

PRIMITIVE_SIZES = {
    "int8_t": 1, "int16_t": 2, "int32_t": 4, "int64_t": 8,
    "float": 4, "double": 8, "boolean": 1, "byte": 1,
}
CPP_TYPES = {
    "int8_t": "int8_t", "int16_t": "int16_t", "int32_t": "int32_t", "int64_t": "int64_t",
    "float": "float", "double": "double", "boolean": "int8_t", "byte": "uint8_t",
    "string": "std::string",
}
INTEGER_TYPES = ("int8_t", "int16_t", "int32_t", "int64_t")


class Field:
    def __init__(self, type_name, name, dim):
        self.type_name = type_name  # primitive, "string" or a struct name
        self.name = name
        self.dim = dim  # None, an int (fixed array) or a field name (variable array)


class Struct:
    def __init__(self, package, name, fields, source):
        self.package = package
        self.name = name
        self.fields = fields
        self.source = source

    @property
    def cpp_name(self):
        return f"{self.package}::{self.name}"

    def is_message(self):
        """Top-level messages start with `int64_t utime` (DESIGN.md)."""
        return bool(self.fields) and self.fields[0].name == "utime" and self.fields[0].type_name == "int64_t"


def fail(source, text):
    sys.exit(f"{source}: {text}")


def parse(path):
    text = path.read_text()
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    package_match = re.search(r"\bpackage\s+(\w+)\s*;", text)
    if not package_match:
        fail(path, "no package declaration")
    package = package_match.group(1)
    structs = []
    for match in re.finditer(r"\bstruct\s+(\w+)\s*\{(.*?)\}", text, flags=re.S):
        fields = []
        for statement in match.group(2).split(";"):
            statement = " ".join(statement.split())
            if not statement or statement.startswith("const "):
                continue
            field_match = re.fullmatch(r"([\w.]+) (\w+) ?((?:\[ ?\w+ ?\] ?)*)", statement)
            if not field_match:
                fail(path, f"cannot parse field '{statement}'")
            type_name, name, dims_text = field_match.groups()
            type_name = type_name.split(".")[-1]
            dims = re.findall(r"\[ ?(\w+) ?\]", dims_text)
            if len(dims) > 1:
                fail(path, f"field '{name}': multi-dimensional arrays are not supported here")
            dim = None
            if dims:
                dim = int(dims[0]) if dims[0].isdigit() else dims[0]
                if isinstance(dim, str):
                    source_fields = [f for f in fields if f.name == dim]
                    if not source_fields or source_fields[0].type_name not in INTEGER_TYPES or source_fields[0].dim is not None:
                        fail(path, f"field '{name}': size '{dim}' must be an earlier integer field")
            fields.append(Field(type_name, name, dim))
        structs.append(Struct(package, match.group(1), fields, path))
    return structs


def min_encoded_size(struct, by_name, seen=()):
    """Fewest bytes one encoded element of `struct` can take (without fingerprint)."""
    if struct.name in seen:
        fail(struct.source, "recursive types are not supported")
    total = 0
    for field in struct.fields:
        if field.type_name in PRIMITIVE_SIZES:
            element = PRIMITIVE_SIZES[field.type_name]
        elif field.type_name == "string":
            element = 5  # int32 length + the terminating NUL
        else:
            element = min_encoded_size(by_name[field.type_name], by_name, seen + (struct.name,))
        if field.dim is None:
            total += element
        elif isinstance(field.dim, int):
            total += element * field.dim
    return total


def dim_sources(struct):
    return {f.dim for f in struct.fields if isinstance(f.dim, str)}


def gen_walker(struct, by_name):
    sources = dim_sources(struct)
    lines = [f"// {struct.source.name}", f"inline bool Walk_{struct.name}(EncodedReader& r) {{"]
    for field in struct.fields:
        if field.name in sources:
            lines.append(f"  int64_t {field.name} = 0;")
            lines.append(f"  if (!r.ReadSigned({PRIMITIVE_SIZES[field.type_name]}, &{field.name})) return false;")
            continue
        count = "1" if field.dim is None else str(field.dim)
        if field.type_name in PRIMITIVE_SIZES:
            size = PRIMITIVE_SIZES[field.type_name]
            lines.append(f"  if (!r.SkipArray({count}, {size})) return false;  // {field.name}")
        elif field.type_name == "string":
            lines.append(f"  if (!r.CheckCount({count}, 5)) return false;  // {field.name}")
            lines.append(f"  for (int64_t i = 0; i < {count}; ++i) {{")
            lines.append("    if (!r.SkipString()) return false;")
            lines.append("  }")
        else:
            nested = by_name.get(field.type_name)
            if nested is None:
                fail(struct.source, f"field '{field.name}': unknown type '{field.type_name}'")
            lines.append(f"  if (!r.CheckCount({count}, {max(1, min_encoded_size(nested, by_name))})) return false;  // {field.name}")
            lines.append(f"  for (int64_t i = 0; i < {count}; ++i) {{")
            lines.append(f"    if (!Walk_{nested.name}(r)) return false;")
            lines.append("  }")
    lines.append("  return true;")
    lines.append("}")
    return "\n".join(lines)


def gen_checks(structs, by_name, out):
    includes = "\n".join(f'#include "lcmtypes/{s.package}/{s.name}.hpp"' for s in structs)
    walkers = "\n\n".join(gen_walker(s, by_name) for s in structs)
    names = "\n".join(
        f"template <>\ninline const char* FullTypeName<{s.cpp_name}>() {{ return \"{s.package}.{s.name}\"; }}"
        for s in structs)
    specialisations = "\n\n".join(
        f"template <>\ninline CheckResult CheckEncoded<{s.cpp_name}>(const uint8_t* data, size_t size) {{\n"
        f"  return CheckTopLevel(data, size, static_cast<uint64_t>({s.cpp_name}::getHash()), &detail::Walk_{s.name});\n}}"
        for s in structs)
    out.write_text(f"""// Generated by lcmtypes/gen_message_support.py from lcmtypes/*.lcm. Do not edit.
#pragma once

#include <cstddef>
#include <cstdint>

{includes}

namespace ddpgfd::lcmtypes {{

enum class CheckResult {{ kOk, kTooShort, kFingerprint, kMalformed, kTrailingBytes }};

inline const char* ToString(CheckResult r) {{
  switch (r) {{
    case CheckResult::kOk: return "ok";
    case CheckResult::kTooShort: return "too short";
    case CheckResult::kFingerprint: return "wrong fingerprint";
    case CheckResult::kMalformed: return "malformed";
    case CheckResult::kTrailingBytes: return "trailing bytes";
  }}
  return "?";
}}

// Bounds-checked cursor over big-endian LCM encoding; all sizes in 64 bits so a
// hostile length field cannot overflow the comparison (the lcm-gen 1.3.1 trap).
struct EncodedReader {{
  const uint8_t* data;
  int64_t size;
  int64_t pos;

  int64_t Remaining() const {{ return size - pos; }}
  bool Skip(int64_t n) {{
    if (n < 0 || n > Remaining()) return false;
    pos += n;
    return true;
  }}
  bool ReadSigned(int bytes, int64_t* value) {{
    if (bytes > Remaining()) return false;
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v = (v << 8) | data[pos + i];
    const int shift = 64 - 8 * bytes;  // sign-extend
    *value = static_cast<int64_t>(v << shift) >> shift;
    pos += bytes;
    return true;
  }}
  // count elements of at least min_bytes each must fit in what is left.
  bool CheckCount(int64_t count, int64_t min_bytes) const {{
    return count >= 0 && count <= Remaining() && count * min_bytes <= Remaining();
  }}
  bool SkipArray(int64_t count, int64_t element_bytes) {{
    return CheckCount(count, element_bytes) && Skip(count * element_bytes);
  }}
  bool SkipString() {{
    int64_t length = 0;  // includes the NUL; lcm-gen assigns length - 1 bytes
    return ReadSigned(4, &length) && length >= 1 && Skip(length);
  }}
}};

namespace detail {{

{walkers}

}}  // namespace detail

inline CheckResult CheckTopLevel(const uint8_t* data, size_t size, uint64_t hash,
                                 bool (*walk)(EncodedReader&)) {{
  if (size < 8) return CheckResult::kTooShort;
  uint64_t found = 0;
  for (int i = 0; i < 8; ++i) found = (found << 8) | data[i];
  if (found != hash) return CheckResult::kFingerprint;
  EncodedReader reader{{data, static_cast<int64_t>(size), 8}};
  if (!walk(reader)) return CheckResult::kMalformed;
  if (reader.pos != static_cast<int64_t>(size)) return CheckResult::kTrailingBytes;
  return CheckResult::kOk;
}}

// Is `data` a well-formed encoding of T? Only then may T::decode() run on it.
template <typename T>
CheckResult CheckEncoded(const uint8_t* data, size_t size);

// "package.type" (lcm-gen 1.3.1 has no getPackageName()).
template <typename T>
const char* FullTypeName();

{names}

{specialisations}

}}  // namespace ddpgfd::lcmtypes
""")


def gen_fill_body(struct):
    lines = [f"inline void FillRandom({struct.cpp_name}& m, RandomFiller& f) {{"]
    for field in struct.fields:
        target = f"m.{field.name}"
        if field.type_name in PRIMITIVE_SIZES or field.type_name == "string":
            value = f"f.Value<{CPP_TYPES[field.type_name]}>()"
            if field.type_name == "boolean":
                value = "f.Bool()"
        else:
            value = None
        if field.name in dim_sources(struct):
            lines.append(f"  {target} = static_cast<{CPP_TYPES[field.type_name]}>(f.Count());")
        elif field.dim is None:
            lines.append(f"  {target} = {value};" if value else f"  FillRandom({target}, f);")
        else:
            if isinstance(field.dim, str):
                lines.append(f"  {target}.resize(static_cast<size_t>(m.{field.dim}));")
            count = field.dim if isinstance(field.dim, int) else f"m.{field.dim}"
            element = value if value else None
            lines.append(f"  for (int64_t i = 0; i < static_cast<int64_t>({count}); ++i) {{")
            lines.append(f"    {target}[i] = {element};" if element else f"    FillRandom({target}[i], f);")
            lines.append("  }")
    lines.append("}")
    return "\n".join(lines)


def gen_fill(structs, out):
    includes = "\n".join(f'#include "lcmtypes/{s.package}/{s.name}.hpp"' for s in structs)
    declarations = "\n".join(f"inline void FillRandom({s.cpp_name}& m, RandomFiller& f);" for s in structs)
    bodies = "\n\n".join(gen_fill_body(s) for s in structs)
    out.write_text(f"""// Generated by lcmtypes/gen_message_support.py from lcmtypes/*.lcm. Do not edit.
// Populated messages for tests: every field set, arrays sized by their num_x field.
#pragma once

#include <cstdint>
#include <random>
#include <string>

{includes}

namespace ddpgfd::lcmtypes {{

class RandomFiller {{
 public:
  explicit RandomFiller(uint64_t seed, int max_count = 6) : rng_(seed), max_count_(max_count) {{}}
  int64_t Count() {{ return std::uniform_int_distribution<int64_t>(0, max_count_)(rng_); }}
  int8_t Bool() {{ return static_cast<int8_t>(rng_() & 1u); }}
  template <typename T>
  T Value() {{
    if constexpr (std::is_same_v<T, std::string>) {{
      std::string s(static_cast<size_t>(Count()), 'a');
      for (auto& c : s) c = static_cast<char>('a' + rng_() % 26);
      return s;
    }} else if constexpr (std::is_floating_point_v<T>) {{
      return static_cast<T>(std::uniform_real_distribution<double>(-1000.0, 1000.0)(rng_));
    }} else {{
      return static_cast<T>(rng_());
    }}
  }}

 private:
  std::mt19937_64 rng_;
  int max_count_;
}};

{declarations}

{bodies}

}}  // namespace ddpgfd::lcmtypes
""")


def gen_list(structs, out):
    messages = [s for s in structs if s.is_message()]
    includes = "\n".join(f'#include "lcmtypes/{s.package}/{s.name}.hpp"' for s in messages)
    type_list = ",\n    ".join(s.cpp_name for s in messages)
    lookups = "\n".join(
        f"  if (fingerprint == {s.cpp_name}::getHash()) return \"{s.package}.{s.name}\";" for s in messages)
    out.write_text(f"""// Generated by lcmtypes/gen_message_support.py from lcmtypes/*.lcm. Do not edit.
#pragma once

#include <cstdint>
#include <string_view>
#include <tuple>

{includes}

namespace ddpgfd::lcmtypes {{

// Every top-level message type (those that start with int64_t utime).
using AllMessageTypes = std::tuple<
    {type_list}>;

// "package.type" of a top-level message fingerprint, or "" if it is not ours.
inline std::string_view TypeNameForFingerprint(int64_t fingerprint) {{
{lookups}
  return {{}};
}}

}}  // namespace ddpgfd::lcmtypes
""")


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out-dir", required=True, type=Path)
    parser.add_argument("lcm_files", nargs="+", type=Path)
    args = parser.parse_args()
    structs = []
    for path in sorted(args.lcm_files):
        structs.extend(parse(path))
    by_name = {s.name: s for s in structs}
    # Nested types first so every walker and filler is declared before use.
    ordered, placed = [], set()

    def place(struct, stack=()):
        if struct.name in placed:
            return
        if struct.name in stack:
            fail(struct.source, "recursive types are not supported")
        for field in struct.fields:
            if field.type_name in by_name:
                place(by_name[field.type_name], stack + (struct.name,))
        placed.add(struct.name)
        ordered.append(struct)

    for struct in structs:
        place(struct)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    gen_checks(ordered, by_name, args.out_dir / "message_checks.h")
    gen_fill(ordered, args.out_dir / "message_fill.h")
    gen_list(ordered, args.out_dir / "message_list.h")


if __name__ == "__main__":
    main()
