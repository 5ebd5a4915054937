#include "launch_substitution.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <utility>

#include "launch_yaml.hpp"

namespace cornfusion::runtime::launch_detail {

namespace {
bool is_space(char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }

std::string trim(const std::string& s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && is_space(s[b])) ++b;
  while (e > b && is_space(s[e - 1])) --e;
  return s.substr(b, e - b);
}
}  // namespace

Substituter::Substituter(const std::map<std::string, std::string>& values, std::vector<std::string> declared)
    : values_(values), declared_(std::move(declared)) {}

bool Substituter::contains(const std::string& text) { return text.find("$(") != std::string::npos; }

std::string Substituter::apply(const std::string& text, const Where& at) const {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    const std::size_t start = text.find("$(", i);
    if (start == std::string::npos) {
      out.append(text, i, std::string::npos);
      break;
    }
    out.append(text, i, start - i);
    // The matching ')': every '(' inside opens a level, so $(env A $(arg b)) nests.
    int depth = 1;
    std::size_t j = start + 2;
    for (; j < text.size() && depth > 0; ++j) {
      if (text[j] == '(') ++depth;
      else if (text[j] == ')') --depth;
    }
    if (depth != 0) fail(at, "unterminated substitution in '" + text + "': '$(' without its ')'");
    const std::string whole = text.substr(start, j - start);
    const std::string inner = apply(text.substr(start + 2, j - 1 - (start + 2)), at);
    out += evaluate(inner, whole, at);
    i = j;
  }
  return out;
}

std::string Substituter::evaluate(const std::string& inner, const std::string& whole, const Where& at) const {
  const std::string body = trim(inner);
  const std::size_t cmd_end = std::min(body.size(), static_cast<std::size_t>(
                                  std::find_if(body.begin(), body.end(), is_space) - body.begin()));
  const std::string command = body.substr(0, cmd_end);
  const std::string rest = trim(body.substr(cmd_end));
  const std::size_t name_end = std::min(rest.size(), static_cast<std::size_t>(
                                   std::find_if(rest.begin(), rest.end(), is_space) - rest.begin()));
  const std::string name = rest.substr(0, name_end);
  const std::string tail = trim(rest.substr(name_end));

  if (command == "arg") {
    if (name.empty() || !tail.empty()) fail(at, "'" + whole + "': $(arg NAME) takes exactly one name");
    if (const auto it = values_.find(name); it != values_.end()) return it->second;
    if (std::find(declared_.begin(), declared_.end(), name) != declared_.end()) {
      fail(at, "'" + whole + "': argument '" + name +
                   "' is used before it is declared (an argument's default may only use the arguments above it)");
    }
    fail(at, "'" + whole + "': unknown argument '" + name + "' (declared: " +
                 (declared_.empty() ? std::string("none") : join(declared_)) + ")" + did_you_mean(name, declared_));
  }
  if (command == "env") {
    if (name.empty()) fail(at, "'" + whole + "': $(env NAME) needs a variable name");
    if (const char* value = std::getenv(name.c_str())) return value;
    if (!tail.empty()) return tail;  // $(env NAME default)
    fail(at, "'" + whole + "': environment variable '" + name +
                 "' is not set (give a default: $(env " + name + " VALUE))");
  }
  fail(at, "'" + whole + "': unknown substitution '" + command + "' (allowed: $(arg NAME), $(env NAME), " +
               "$(env NAME default))");
}

}  // namespace cornfusion::runtime::launch_detail
