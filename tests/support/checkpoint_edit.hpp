#pragma once
// Damaged checkpoints for restore tests: a well-formed container with one section replaced or removed.
#include <functional>
#include <string>

#include "common/errors.hpp"
#include "common/io/checkpoint.hpp"

namespace bagnold::test {

// Copies one section of any type (each getter refuses a section of another type).
inline void copy_section(const CheckpointReader& in, const std::string& name, CheckpointWriter& out) {
  try {
    out.put_u64(name, in.get_u64(name));
    return;
  } catch (const InputError&) {}
  try {
    out.put_f64(name, in.get_f64(name));
    return;
  } catch (const InputError&) {}
  try {
    out.put_u64s(name, in.get_u64s(name));
    return;
  } catch (const InputError&) {}
  try {
    out.put_f64s(name, in.get_f64s(name));
    return;
  } catch (const InputError&) {}
  try {
    out.put_string(name, in.get_string(name));
    return;
  } catch (const InputError&) {}
  out.put_bytes(name, in.get_bytes(name));
}

// The container `bytes` with section `name` replaced by what `edit` writes (nothing: removed).
inline std::string rewrite_section(const std::string& bytes, const std::string& name,
                                   const std::function<void(CheckpointWriter&)>& edit) {
  const CheckpointReader in = CheckpointReader::from_bytes(bytes, "test checkpoint");
  CheckpointWriter out;
  for (const std::string& s : in.names()) {
    if (s == name) edit(out);
    else copy_section(in, s, out);
  }
  return out.bytes();
}

} // namespace bagnold::test
