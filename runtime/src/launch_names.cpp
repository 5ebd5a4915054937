#include "launch_names.hpp"

#include <cctype>

namespace cornfusion::runtime::launch_detail {

namespace {
bool is_word_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; }

// "/a/b" -> "" if every token is an identifier, else the reason.
std::string check_tokens(const std::string& absolute) {
  std::size_t i = 1;
  while (i <= absolute.size()) {
    const std::size_t end = absolute.find('/', i);
    const std::string token = absolute.substr(i, end == std::string::npos ? std::string::npos : end - i);
    if (token.empty()) return "empty name token (\"//\" or a trailing \"/\")";
    if (!is_identifier(token)) {
      return "'" + token + "' is not a valid name token (letters, digits and '_', not starting with a digit)";
    }
    if (end == std::string::npos) break;
    i = end + 1;
  }
  return "";
}
}  // namespace

bool is_identifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0])) != 0) return false;
  for (const char c : s) {
    if (!is_word_char(c)) return false;
  }
  return true;
}

bool is_process_name(const std::string& s) {
  if (s.empty()) return false;
  for (const char c : s) {
    if (!is_word_char(c)) return false;
  }
  return true;
}

std::string normalize_namespace(const std::string& ns, std::string& error) {
  std::string out = "/";
  for (const char c : ns) {
    if (c != '/' || out.back() != '/') out += c;  // "$(arg ns)/sinks" with ns = "/" is "/sinks"
  }
  while (out.size() > 1 && out.back() == '/') out.pop_back();
  if (out == "/") return out;
  error = check_tokens(out);
  return error.empty() ? out : "";
}

std::string resolve_name(const std::string& name, const std::string& ns, std::string& error) {
  if (name.empty()) {
    error = "empty topic name";
    return "";
  }
  if (name[0] == '~') {
    error = "private names ('~') are not supported";
    return "";
  }
  const std::string full = name[0] == '/' ? name : (ns == "/" ? "/" : ns + "/") + name;
  if (full == "/") {
    error = "'/' is not a topic name";
    return "";
  }
  error = check_tokens(full);
  return error.empty() ? full : "";
}

}  // namespace cornfusion::runtime::launch_detail
