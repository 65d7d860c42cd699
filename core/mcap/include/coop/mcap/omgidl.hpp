/// @file
/// Self-contained OMG IDL schema text for MCAP "omgidl" schemas. MCAP readers (Foxglove's
/// omgidl parser among them) do not resolve `#include`: a schema must carry every definition
/// its type refers to.
#pragma once

#include <map>
#include <string>

namespace coop::mcap {

/// The schema encoding for OMG IDL text.
inline constexpr const char* kOmgIdl = "omgidl";

/// Returns the text of IDL file `file` (a key of `files`, e.g. "sensors.idl") preceded by every
/// file it includes, transitively and each once, in dependency order. The `#include` lines are
/// kept as comments. Throws Error naming the file when an included file is missing.
std::string omgidl_schema(const std::string& file, const std::map<std::string, std::string>& files);

}  // namespace coop::mcap
