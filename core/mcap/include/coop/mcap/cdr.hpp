/// @file
/// Decoding of plain CDR samples (XCDR1, final types: what Fast DDS 2.9 writes) driven by the
/// omgidl schema stored in the recording, so a tool can turn any recorded topic into named
/// columns without compiled-in knowledge of the types.
///
/// IDL subset: modules, structs, enums, constants (integer), typedefs, the primitive types,
/// bounded and unbounded strings and sequences, fixed arrays, annotations (ignored). Unions,
/// wide strings, maps and inheritance are refused with an Error naming the line.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace coop::mcap {

class CdrSchema {
 public:
  /// Parses `idl` and selects the struct `type` (fully scoped, e.g. "coop::Imu"). Throws Error.
  CdrSchema(const std::string& idl, const std::string& type);
  ~CdrSchema();
  CdrSchema(CdrSchema&&) noexcept;
  CdrSchema& operator=(CdrSchema&&) noexcept;

  /// One name per column: nested struct members joined with '.', fixed arrays expanded as
  /// name[i]; a sequence or a string is one column ("[a b c]", "{x=1 y=2}" for structs inside).
  const std::vector<std::string>& columns() const;
  /// Decodes one sample, starting with its 4-byte encapsulation header (CDR_LE or CDR_BE), into
  /// one text per column: numbers in full precision, enums by name, strings as they are.
  /// Throws Error if the bytes end early or the encapsulation is not plain CDR.
  std::vector<std::string> decode(const std::uint8_t* data, std::size_t size) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coop::mcap
