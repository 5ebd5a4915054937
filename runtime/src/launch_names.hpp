// Internal to the launch loader: names of processes, components, namespaces and topics.
#pragma once

#include <string>

namespace cornfusion::runtime::launch_detail {

/// [A-Za-z_][A-Za-z0-9_]* : argument and component names, and each token of a topic or namespace.
bool is_identifier(const std::string& s);
/// [A-Za-z0-9_]+ : process names.
bool is_process_name(const std::string& s);

/// `ns` as an absolute namespace: a leading slash added, repeated and trailing ones dropped
/// ("robot1/" -> "/robot1", "//a//b" -> "/a/b", "" -> "/").
/// Returns "" and sets `error` if a token is not an identifier.
std::string normalize_namespace(const std::string& ns, std::string& error);

/// `name` fully qualified: absolute names ("/a/b") stay, relative ones ("b", "a/b") resolve in
/// `ns` (an absolute namespace). Returns "" and sets `error` for an invalid name (empty tokens,
/// a trailing slash, '~', tokens that are not identifiers).
std::string resolve_name(const std::string& name, const std::string& ns, std::string& error);

}  // namespace cornfusion::runtime::launch_detail
