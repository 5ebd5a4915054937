#include "message_yaml.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <regex>

namespace cornfusion::tools {

namespace {

template <typename F>
std::string floating(F v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);  // shortest round-trip form
  std::string s(buf, res.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";  // 1 -> 1.0: still a float when read back
  return s;
}

bool reads_as_other_scalar(const std::string& s) {
  static const std::regex special(
      "^(true|True|TRUE|false|False|FALSE|yes|Yes|YES|no|No|NO|on|On|ON|off|Off|OFF|null|Null|NULL|~|"
      "[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)([eE][-+]?[0-9]+)?|0x[0-9a-fA-F]+|0o[0-7]+|"
      "[-+]?\\.(inf|Inf|INF)|\\.(nan|NaN|NAN))$");
  return std::regex_match(s, special);
}

}  // namespace

std::string yaml_bool(bool v) { return v ? "true" : "false"; }
std::string yaml_int(int64_t v) { return std::to_string(v); }
std::string yaml_uint(uint64_t v) { return std::to_string(v); }
std::string yaml_float(float v) { return floating(v); }
std::string yaml_double(double v) { return floating(v); }

std::string yaml_string(const std::string& v) {
  bool plain = !v.empty() && !reads_as_other_scalar(v);
  bool printable = true;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const auto c = static_cast<unsigned char>(v[i]);
    const bool word = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                      c == '/' || (i > 0 && (c == '.' || c == '-' || c == '+'));
    if (!word) plain = false;
    if (c < 0x20 || c == 0x7f) printable = false;
  }
  if (plain) return v;
  std::string out;
  if (printable) {  // single quotes: only ' itself needs escaping (doubled)
    out = "'";
    for (char c : v) out += c == '\'' ? std::string("''") : std::string(1, c);
    return out + "'";
  }
  out = "\"";
  for (char ch : v) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", static_cast<unsigned>(c));
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

}  // namespace cornfusion::tools
