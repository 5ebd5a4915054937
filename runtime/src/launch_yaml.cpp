#include "launch_yaml.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <limits>
#include <sstream>
#include <utility>

#include "cornfusion/runtime/launch.hpp"

namespace cornfusion::runtime::launch_detail {

Where where(const std::string& file, const YAML::Mark& mark) {
  if (mark.line < 0 || mark.column < 0) return Where{file, 0, 0};
  return Where{file, mark.line + 1, mark.column + 1};
}

void fail(const Where& at, const std::string& message) { throw LaunchError(at.file, at.line, at.column, message); }

Where position_of(const YAML::Node& node, const Where& fallback) {
  // An empty value (`key:`) is marked where the next token starts: report its key instead.
  if (!node.IsDefined() || node.IsNull()) return fallback;
  const Where w = where(fallback.file, node.Mark());
  return w.line > 0 ? w : fallback;
}

namespace {

bool is_string_tagged(const YAML::Node& n) {
  const std::string& tag = n.Tag();
  return tag == "!" || tag == "tag:yaml.org,2002:str";
}

Value read_node(const YAML::Node& node, const Where& fallback, const Substituter* subst, bool own_positions);

// A plain scalar that contained $(...): its substituted text means what it would mean in YAML.
void reread(Value& v) {
  YAML::Node node;
  try {
    node = YAML::Load(v.raw);
  } catch (const YAML::Exception&) {
    return;  // not YAML on its own ("a: b: c"): stays a plain scalar with that text
  }
  Value r = read_node(node, v.at, nullptr, false);
  r.substituted = true;
  r.raw = v.raw;
  v = std::move(r);
}

Value read_node(const YAML::Node& node, const Where& fallback, const Substituter* subst, bool own_positions) {
  Value v;
  v.at = own_positions ? position_of(node, fallback) : fallback;
  if (!node.IsDefined()) return v;
  switch (node.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      v.kind = Value::Kind::kNull;
      break;
    case YAML::NodeType::Scalar:
      v.kind = Value::Kind::kScalar;
      v.text = node.Scalar();
      v.quoted = is_string_tagged(node);
      if (subst != nullptr && Substituter::contains(v.text)) {
        v.substituted = true;
        v.raw = subst->apply(v.text, v.at);
        v.text = v.raw;
        if (!v.quoted) reread(v);
      }
      break;
    case YAML::NodeType::Sequence:
      v.kind = Value::Kind::kSequence;
      for (const YAML::Node& item : node) v.items.push_back(read_node(item, v.at, subst, own_positions));
      break;
    case YAML::NodeType::Map:
      v.kind = Value::Kind::kMap;
      break;
  }
  return v;
}

std::string kind_name(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Scalar: return "the scalar '" + node.Scalar() + "'";
    default: return "empty";
  }
}

bool all_of_digits(const std::string& s, std::size_t from, int base) {
  if (from >= s.size()) return false;
  for (std::size_t i = from; i < s.size(); ++i) {
    const char c = s[i];
    const bool ok = base == 16 ? std::isxdigit(static_cast<unsigned char>(c)) != 0
                               : (c >= '0' && c < static_cast<char>('0' + base));
    if (!ok) return false;
  }
  return true;
}

std::string format_number(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

// Edits (insert, delete, replace, swap two neighbours) that turn a into b.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

}  // namespace

Value read_value(const YAML::Node& node, const Where& fallback, const Substituter& subst) {
  return read_node(node, fallback, &subst, true);
}

std::vector<Entry> map_entries(const YAML::Node& node, const Where& at, const std::string& what,
                               const std::vector<std::string>& allowed) {
  std::vector<Entry> out;
  if (!node.IsDefined() || node.IsNull()) return out;
  const Where self = position_of(node, at);
  if (!node.IsMap()) fail(self, what + " must be a mapping (key: value), not " + kind_name(node));
  for (auto it = node.begin(); it != node.end(); ++it) {
    const Where key_at = position_of(it->first, self);
    if (!it->first.IsScalar()) fail(key_at, "the keys of " + what + " must be plain names");
    Entry e;
    e.key = it->first.Scalar();
    e.key_at = key_at;
    e.value = it->second;
    e.value_at = it->second.IsNull() ? key_at : position_of(it->second, key_at);
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), e.key) == allowed.end()) {
      fail(key_at, "unknown key '" + e.key + "' in " + what + " (allowed: " + join(allowed) + ")" +
                       did_you_mean(e.key, allowed));
    }
    if (const Entry* first = find_entry(out, e.key)) {
      fail(key_at, "duplicate key '" + e.key + "' in " + what + " (first at line " +
                       std::to_string(first->key_at.line) + ", column " + std::to_string(first->key_at.column) + ")");
    }
    out.push_back(std::move(e));
  }
  return out;
}

const Entry* find_entry(const std::vector<Entry>& entries, const std::string& key) {
  for (const Entry& e : entries) {
    if (e.key == key) return &e;
  }
  return nullptr;
}

std::string as_string(const Value& v, const std::string& what) {
  if (v.substituted) return v.raw;
  if (v.kind == Value::Kind::kScalar) return v.text;
  fail(v.at, what + ": expected a string, got " + describe(v));
}

bool as_bool(const Value& v, const std::string& what) {
  if (v.kind == Value::Kind::kScalar && !v.quoted) {
    if (const auto b = parse_bool(v.text)) return *b;
  }
  fail(v.at, what + ": expected a bool (true or false), got " + describe(v));
}

int64_t as_int(const Value& v, const std::string& what, std::optional<int64_t> min, std::optional<int64_t> max) {
  std::optional<int64_t> x;
  if (v.kind == Value::Kind::kScalar && !v.quoted) x = parse_int(v.text);
  if (!x) fail(v.at, what + ": expected an int, got " + describe(v));
  if (min && *x < *min) fail(v.at, what + " must be at least " + std::to_string(*min) + ", got " + v.text);
  if (max && *x > *max) fail(v.at, what + " must be at most " + std::to_string(*max) + ", got " + v.text);
  return *x;
}

double as_double(const Value& v, const std::string& what, std::optional<double> min) {
  std::optional<double> x;
  if (v.kind == Value::Kind::kScalar && !v.quoted) x = parse_double(v.text);
  if (!x) fail(v.at, what + ": expected a number, got " + describe(v));
  if (min && !(*x >= *min)) fail(v.at, what + " must be at least " + format_number(*min) + ", got " + v.text);
  return *x;
}

std::vector<std::string> as_string_list(const Value& v, const std::string& what) {
  if (v.kind != Value::Kind::kSequence) fail(v.at, what + ": expected a list of strings, got " + describe(v));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.items.size(); ++i) {
    out.push_back(as_string(v.items[i], what + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::string as_choice(const Value& v, const std::string& what, const std::vector<std::string>& allowed) {
  const std::string s = as_string(v, what);
  if (std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
    fail(v.at, what + ": '" + s + "' is not one of " + join(allowed, " | ") + did_you_mean(s, allowed));
  }
  return s;
}

std::optional<bool> parse_bool(const std::string& text) {
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;
  return std::nullopt;
}

std::optional<int64_t> parse_int(const std::string& text) {
  int base = 10;
  std::size_t from = 0;    // where from_chars starts reading
  std::size_t digits = 0;  // where the digits start
  if (text.rfind("0x", 0) == 0) {
    base = 16;
    from = digits = 2;
  } else if (text.rfind("0o", 0) == 0) {
    base = 8;
    from = digits = 2;
  } else if (!text.empty() && text[0] == '+') {
    from = digits = 1;  // from_chars reads a '-' itself, not a '+'
  } else if (!text.empty() && text[0] == '-') {
    digits = 1;
  }
  if (!all_of_digits(text, digits, base)) return std::nullopt;
  int64_t x = 0;
  const char* last = text.data() + text.size();
  const auto [end, ec] = std::from_chars(text.data() + from, last, x, base);
  if (ec != std::errc() || end != last) return std::nullopt;  // also: out of the int64 range
  return x;
}

std::optional<double> parse_double(const std::string& text) {
  std::size_t i = 0;
  const bool negative = !text.empty() && text[0] == '-';
  if (!text.empty() && (text[0] == '+' || text[0] == '-')) i = 1;
  const std::string body = text.substr(i);
  if (body == ".inf" || body == ".Inf" || body == ".INF") {
    return negative ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  }
  if (i == 0 && (body == ".nan" || body == ".NaN" || body == ".NAN")) return std::numeric_limits<double>::quiet_NaN();
  // [-+]? ( \.[0-9]+ | [0-9]+ ( \.[0-9]* )? ) ( [eE][-+]?[0-9]+ )?
  std::size_t j = 0;
  std::size_t digits = 0;
  while (j < body.size() && std::isdigit(static_cast<unsigned char>(body[j]))) ++j, ++digits;
  if (j < body.size() && body[j] == '.') {
    ++j;
    while (j < body.size() && std::isdigit(static_cast<unsigned char>(body[j]))) ++j, ++digits;
  }
  if (digits == 0) return std::nullopt;
  if (j < body.size() && (body[j] == 'e' || body[j] == 'E')) {
    ++j;
    if (j < body.size() && (body[j] == '+' || body[j] == '-')) ++j;
    if (!all_of_digits(body, j, 10)) return std::nullopt;
    j = body.size();
  }
  if (j != body.size()) return std::nullopt;
  double x = 0.0;
  const char* first = text.data() + (text[0] == '+' ? 1 : 0);
  const char* last = text.data() + text.size();
  const auto [end, ec] = std::from_chars(first, last, x, std::chars_format::general);
  if (ec != std::errc() || end != last) return std::nullopt;
  return x;
}

std::string describe(const Value& v) {
  switch (v.kind) {
    case Value::Kind::kNull: return "no value";
    case Value::Kind::kSequence: return "a list";
    case Value::Kind::kMap: return "a mapping";
    case Value::Kind::kScalar: break;
  }
  if (v.quoted) return "\"" + v.text + "\" (quoted, so a string)";
  return "'" + v.text + "'";
}

std::string join(const std::vector<std::string>& items, const std::string& separator) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += separator;
    out += items[i];
  }
  return out;
}

std::string did_you_mean(const std::string& name, const std::vector<std::string>& candidates) {
  const std::string* best = nullptr;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(name, c);
    const bool prefix = std::min(name.size(), c.size()) >= 3 && (c.rfind(name, 0) == 0 || name.rfind(c, 0) == 0);
    const bool near = d <= std::max<std::size_t>(1, name.size() / 3) || prefix;
    if (d > 0 && near && d < best_distance) {
      best_distance = d;
      best = &c;
    }
  }
  return best == nullptr ? "" : " (did you mean '" + *best + "'?)";
}

}  // namespace cornfusion::runtime::launch_detail
