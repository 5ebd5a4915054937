// The launch-file loader: YAML -> LaunchDescription, every problem a LaunchError with its place.
// Schema and examples: docs/launch-files.md.
#include "cornfusion/runtime/launch.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "cornfusion/runtime/qos.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "launch_names.hpp"
#include "launch_params.hpp"
#include "launch_substitution.hpp"
#include "launch_yaml.hpp"

namespace cornfusion::runtime {

namespace {
std::string location(const std::string& file, int line, int column) {
  std::string s = file;
  if (line > 0) {
    s += ":" + std::to_string(line);
    if (column > 0) s += ":" + std::to_string(column);
  }
  return s;
}
}  // namespace

LaunchError::LaunchError(const std::string& file, int line, int column, const std::string& message)
    : std::runtime_error(location(file, line, column) + ": " + message),
      file_(file),
      line_(line),
      column_(column),
      message_(message) {}

namespace {

using namespace launch_detail;
namespace fs = std::filesystem;

const std::vector<std::string> kTopKeys = {"arguments", "include", "dds", "strict_graph", "processes"};
const std::vector<std::string> kArgumentKeys = {"default", "description"};
const std::vector<std::string> kIncludeKeys = {"file", "args"};
const std::vector<std::string> kDdsKeys = {"enabled",          "domain_id", "discovery",     "initial_peers",
                                           "interfaces",       "discovery_server", "transport", "shm_segment_mb"};
const std::vector<std::string> kProcessKeys = {"name",    "threads",         "use_sim_time", "diagnostics_period_s",
                                               "respawn", "respawn_delay_s", "max_respawns", "required", "components"};
const std::vector<std::string> kComponentKeys = {"class", "name", "namespace",    "parameters", "parameter_files",
                                                 "remap", "qos",  "on_exception", "concurrency"};
const std::vector<std::string> kQosKeys = {"profile", "depth", "reliability", "history", "durability", "deadline_s"};
const std::vector<std::string> kQosProfiles = {"sensor_data", "reliable", "latched", "default"};

std::string location(const Where& at) { return location(at.file, at.line, at.column); }

/// An `arguments:` entry.
struct ArgumentDecl {
  std::string name;
  Where at;
  std::optional<YAML::Node> default_value;  ///< none: required
  Where default_at;
};

/// A launch file read and parsed, not yet interpreted.
struct ParsedFile {
  std::string path;      ///< as shown in messages
  fs::path absolute;     ///< lexically normal absolute path (parameter files are found from it)
  fs::path canonical;    ///< symlinks resolved (include cycles are found with it)
  YAML::Node root;
  std::vector<Entry> top;
  std::vector<ArgumentDecl> arguments;
  Where arguments_at;    ///< the `arguments:` key, else the top of the file
  std::vector<std::string> argument_names() const {
    std::vector<std::string> names;
    for (const ArgumentDecl& a : arguments) names.push_back(a.name);
    return names;
  }
};

/// A value given for an argument: a command-line override or an include's `args:` entry.
struct Supplied {
  std::string name;
  std::string value;
  Where at;
};

/// `p` made absolute (from the working directory) and lexically normal; `p` itself if that fails.
fs::path absolute_path(const std::string& p) {
  std::error_code ec;
  const fs::path a = fs::absolute(p, ec);
  return (ec ? fs::path(p) : a).lexically_normal();
}

/// The one YAML document of `shown`. @throws LaunchError: unreadable, syntax error, empty, several documents.
YAML::Node read_yaml_file(const std::string& shown, const std::string& kind) {
  std::error_code ec;
  if (!fs::is_regular_file(shown, ec)) throw LaunchError(shown, 0, 0, "cannot read " + kind + ": no such file");
  std::ifstream in(shown);
  if (!in) throw LaunchError(shown, 0, 0, "cannot read " + kind);
  std::stringstream text;
  text << in.rdbuf();
  std::vector<YAML::Node> docs;
  try {
    docs = YAML::LoadAll(text.str());
  } catch (const YAML::ParserException& e) {
    fail(where(shown, e.mark), "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    fail(where(shown, e.mark), "YAML error: " + e.msg);
  }
  if (docs.size() > 1) fail(where(shown, docs[1].Mark()), "a " + kind + " holds one YAML document, not several");
  if (docs.empty() || docs[0].IsNull()) return YAML::Node();
  return docs[0];
}

DdsOptions::Discovery discovery_of(const std::string& s) {
  if (s == "multicast") return DdsOptions::Discovery::kMulticast;
  if (s == "peers") return DdsOptions::Discovery::kPeers;
  if (s == "server") return DdsOptions::Discovery::kServer;
  return DdsOptions::Discovery::kLocalhost;
}

bool is_ipv4(const std::string& s) {
  int parts = 0;
  std::size_t i = 0;
  while (true) {
    std::size_t j = i;
    while (j < s.size() && j - i < 4 && s[j] >= '0' && s[j] <= '9') ++j;
    if (j == i || j - i > 3 || std::stoi(s.substr(i, j - i)) > 255) return false;
    ++parts;
    if (j == s.size()) return parts == 4;
    if (s[j] != '.' || parts == 4) return false;
    i = j + 1;
  }
}

bool is_ipv4_port(const std::string& s) {
  const std::size_t colon = s.rfind(':');
  if (colon == std::string::npos || !is_ipv4(s.substr(0, colon))) return false;
  const std::string port = s.substr(colon + 1);
  if (port.empty() || port.size() > 5 || !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return false;
  }
  const int n = std::stoi(port);
  return n >= 1 && n <= 65535;
}

/// The first field in which two DdsOptions differ, or "".
std::string dds_difference(const DdsOptions& a, const DdsOptions& b) {
  if (a.enabled != b.enabled) return "enabled";
  if (a.domain_id != b.domain_id) return "domain_id";
  if (a.discovery != b.discovery) return "discovery";
  if (a.initial_peers != b.initial_peers) return "initial_peers";
  if (a.interfaces != b.interfaces) return "interfaces";
  if (a.discovery_server != b.discovery_server) return "discovery_server";
  if (a.transport != b.transport) return "transport";
  if (a.shm_segment_mb != b.shm_segment_mb) return "shm_segment_mb";
  return "";
}

class Loader {
 public:
  explicit Loader(const ComponentRegistry& registry) : registry_(registry) {}

  LaunchDescription load(const std::string& path, const std::vector<std::string>& overrides) {
    out_.file = path;
    const ParsedFile f = parse(path);
    const std::vector<Supplied> supplied = parse_overrides(f, overrides);
    check_supplied(f, supplied, true);
    check_required(f, supplied, nullptr);
    out_.arguments = resolve_arguments(f, supplied);
    stack_.push_back({f.canonical, f.path});
    load_body(f, out_.arguments);
    if (out_.processes.empty()) {
      fail(Where{path, 1, 1}, "no processes: a launch file (with its includes) needs a 'processes:' list");
    }
    for (LaunchProcess& p : out_.processes) p.container.dds = dds_ ? dds_->first : DdsOptions{};
    out_.strict_graph = strict_ ? strict_->first : false;
    return std::move(out_);
  }

 private:
  /// Per file while its body is read.
  struct Context {
    const ParsedFile& file;
    const Substituter& subst;
    std::optional<fs::path> root_absolute;  ///< the directory holding config/, once looked for
    fs::path root_shown;
  };

  ParsedFile parse(const std::string& shown) {
    ParsedFile f;
    f.path = shown;
    f.absolute = absolute_path(shown);
    std::error_code ec;
    f.canonical = fs::weakly_canonical(f.absolute, ec);
    if (ec) f.canonical = f.absolute;
    f.root = read_yaml_file(shown, "launch file");
    const Where top{shown, 1, 1};
    if (f.root.IsNull()) fail(top, "empty launch file (expected keys: " + join(kTopKeys) + ")");
    f.top = map_entries(f.root, top, "the launch file", kTopKeys);
    f.arguments_at = top;
    if (const Entry* a = find_entry(f.top, "arguments")) {
      f.arguments_at = a->key_at;
      for (const Entry& e : map_entries(a->value, a->value_at, "arguments", {})) {
        if (!is_identifier(e.key)) {
          fail(e.key_at, "argument name '" + e.key + "' must be letters, digits and '_', not starting with a digit");
        }
        ArgumentDecl d{e.key, e.key_at, std::nullopt, e.value_at};
        if (e.value.IsMap()) {
          const std::vector<Entry> fields = map_entries(e.value, e.value_at, "argument '" + e.key + "'", kArgumentKeys);
          if (const Entry* def = find_entry(fields, "default")) {
            if (!def->value.IsNull()) d.default_value = def->value;
            d.default_at = def->value_at;
          }
          if (const Entry* desc = find_entry(fields, "description"); desc && !desc->value.IsScalar()) {
            fail(desc->value_at, "argument '" + e.key + "': description must be text");
          }
        } else if (!e.value.IsNull()) {
          d.default_value = e.value;
        }
        if (d.default_value && !d.default_value->IsScalar()) {
          fail(d.default_at, "argument '" + e.key + "': a default is a scalar (quote a list: \"[1, 2]\")");
        }
        f.arguments.push_back(std::move(d));
      }
    }
    return f;
  }

  static std::vector<Supplied> parse_overrides(const ParsedFile& f, const std::vector<std::string>& overrides) {
    std::vector<Supplied> out;
    for (const std::string& o : overrides) {
      const std::size_t sep = o.find(":=");
      if (sep == std::string::npos || sep == 0) {
        fail(f.arguments_at, "argument override '" + o + "' is not name:=value");
      }
      out.push_back({o.substr(0, sep), o.substr(sep + 2), f.arguments_at});
    }
    return out;
  }

  static void check_supplied(const ParsedFile& f, const std::vector<Supplied>& supplied, bool command_line) {
    const std::vector<std::string> names = f.argument_names();
    const std::string declared = names.empty() ? std::string("none") : join(names);
    for (const Supplied& s : supplied) {
      if (std::find(names.begin(), names.end(), s.name) != names.end()) continue;
      if (command_line) {
        fail(s.at, "override '" + s.name + ":=" + s.value + "' sets argument '" + s.name + "', which " + f.path +
                       " does not declare (declared: " + declared + ")" + did_you_mean(s.name, names));
      }
      fail(s.at, "argument '" + s.name + "' is not declared by " + f.path + " (declared: " + declared + ")" +
                     did_you_mean(s.name, names));
    }
  }

  static bool is_supplied(const std::vector<Supplied>& supplied, const std::string& name) {
    return std::any_of(supplied.begin(), supplied.end(), [&](const Supplied& s) { return s.name == name; });
  }

  /// @param site  the include entry, for included files (errors are reported there).
  static void check_required(const ParsedFile& f, const std::vector<Supplied>& supplied, const Where* site) {
    for (const ArgumentDecl& a : f.arguments) {
      if (a.default_value || is_supplied(supplied, a.name)) continue;
      if (site != nullptr) {
        fail(*site, "included file " + f.path + " requires argument '" + a.name + "' (it has no default): " +
                        "give it in args:");
      }
      fail(a.at, "argument '" + a.name + "' is required (it has no default): pass " + a.name + ":=VALUE");
    }
  }

  static std::map<std::string, std::string> resolve_arguments(const ParsedFile& f,
                                                              const std::vector<Supplied>& supplied) {
    std::map<std::string, std::string> values;
    const Substituter subst(values, f.argument_names());
    for (const ArgumentDecl& a : f.arguments) {
      std::optional<std::string> given;
      for (const Supplied& s : supplied) {
        if (s.name == a.name) given = s.value;  // the last one wins, as on a command line
      }
      if (given) {
        values[a.name] = *given;
      } else {
        values[a.name] = as_string(read_value(*a.default_value, a.default_at, subst), "argument '" + a.name + "'");
      }
    }
    return values;
  }

  void load_body(const ParsedFile& f, const std::map<std::string, std::string>& args) {
    const Substituter subst(args, f.argument_names());
    Context ctx{f, subst, std::nullopt, {}};
    if (const Entry* e = find_entry(f.top, "dds")) read_dds(ctx, *e);
    if (const Entry* e = find_entry(f.top, "strict_graph")) {
      const bool strict = as_bool(read_value(e->value, e->value_at, subst), "strict_graph");
      if (!strict_) {
        strict_ = std::make_pair(strict, e->key_at);
      } else if (strict_->first != strict) {
        fail(e->key_at, "strict_graph differs from the one at " + location(strict_->second) +
                            " (an included file's strict_graph must agree or be absent)");
      }
    }
    if (const Entry* e = find_entry(f.top, "processes")) {
      if (!e->value.IsNull() && !e->value.IsSequence()) fail(e->value_at, "processes must be a list");
      for (const YAML::Node& p : e->value) read_process(ctx, p, e->value_at);
    }
    if (const Entry* e = find_entry(f.top, "include")) {
      if (!e->value.IsNull() && !e->value.IsSequence()) {
        fail(e->value_at, "include must be a list of {file: ..., args: {...}}");
      }
      for (const YAML::Node& i : e->value) include(ctx, i, e->value_at);
    }
  }

  void include(Context& ctx, const YAML::Node& node, const Where& list_at) {
    const Where at = position_of(node, list_at);
    const std::vector<Entry> fields = map_entries(node, at, "include entry", kIncludeKeys);
    const Entry* file = find_entry(fields, "file");
    if (file == nullptr) fail(at, "include entry needs 'file' (a path relative to " + ctx.file.path + ")");
    const Value fv = read_value(file->value, file->value_at, ctx.subst);
    const std::string rel = as_string(fv, "include file");
    const std::string shown = fs::path(rel).is_absolute()
                                  ? fs::path(rel).lexically_normal().string()
                                  : (fs::path(ctx.file.path).parent_path() / rel).lexically_normal().string();
    std::error_code ec;
    if (!fs::is_regular_file(shown, ec)) fail(fv.at, "included file '" + shown + "' does not exist");
    const fs::path canonical = fs::weakly_canonical(absolute_path(shown), ec);
    for (std::size_t i = 0; i < stack_.size(); ++i) {
      if (stack_[i].first != canonical) continue;
      std::string chain;
      for (std::size_t j = i; j < stack_.size(); ++j) chain += stack_[j].second + " -> ";
      fail(fv.at, "include cycle: " + chain + shown);
    }
    std::vector<Supplied> supplied;
    if (const Entry* args = find_entry(fields, "args")) {
      for (const Entry& a : map_entries(args->value, args->value_at, "include args", {})) {
        const Value v = read_value(a.value, a.value_at, ctx.subst);
        supplied.push_back({a.key, as_string(v, "argument '" + a.key + "'"), a.key_at});
      }
    }
    const auto included_from = [&](const LaunchError& e) {
      return LaunchError(e.file(), e.line(), e.column(), e.message() + "\n  included from " + location(fv.at));
    };
    ParsedFile child;
    try {
      child = parse(shown);
    } catch (const LaunchError& e) {
      throw included_from(e);
    }
    check_supplied(child, supplied, false);
    check_required(child, supplied, &fv.at);
    stack_.push_back({child.canonical, shown});
    try {
      load_body(child, resolve_arguments(child, supplied));
    } catch (const LaunchError& e) {
      throw included_from(e);
    }
    stack_.pop_back();
  }

  // The first dds: section read is the one in effect (the top-level file's, else the first included
  // one's); a later section may only repeat its values, field by field.
  void read_dds(const Context& ctx, const Entry& section) {
    DdsOptions d = dds_ ? dds_->first : DdsOptions{};
    std::vector<std::pair<std::string, Where>> given;
    for (const Entry& e : map_entries(section.value, section.value_at, "dds", kDdsKeys)) {
      const Value v = read_value(e.value, e.value_at, ctx.subst);
      const std::string what = "dds." + e.key;
      given.emplace_back(e.key, e.key_at);
      if (e.key == "enabled") {
        d.enabled = as_bool(v, what);
      } else if (e.key == "domain_id") {
        d.domain_id = static_cast<uint32_t>(as_int(v, what, 0, 232));
      } else if (e.key == "discovery") {
        d.discovery = discovery_of(as_choice(v, what, {"localhost", "multicast", "peers", "server"}));
      } else if (e.key == "initial_peers" || e.key == "interfaces") {
        std::vector<std::string> addresses = as_string_list(v, what);
        for (std::size_t i = 0; i < addresses.size(); ++i) {
          if (!is_ipv4(addresses[i])) {
            fail(v.items[i].at, what + ": '" + addresses[i] + "' is not an IPv4 address (like 10.0.0.2)");
          }
        }
        (e.key == "initial_peers" ? d.initial_peers : d.interfaces) = std::move(addresses);
      } else if (e.key == "discovery_server") {
        d.discovery_server = as_string(v, what);
        if (!is_ipv4_port(d.discovery_server)) {
          fail(v.at, what + ": '" + d.discovery_server + "' is not ip:port (like 10.0.0.1:11811)");
        }
      } else if (e.key == "transport") {
        d.transport = as_choice(v, what, {"shm_udp", "udp"}) == "udp" ? DdsOptions::Transport::kUdp
                                                                       : DdsOptions::Transport::kShmUdp;
      } else if (e.key == "shm_segment_mb") {
        d.shm_segment_mb = static_cast<uint32_t>(as_int(v, what, 1, 4095));
      }
    }
    if (dds_) {
      const std::string diff = dds_difference(dds_->first, d);
      for (const auto& [key, at] : given) {
        if (key == diff) {
          fail(at, "dds." + key + " differs from the dds: section in effect, at " + location(dds_->second) +
                       " (an included file's dds: must agree with it, or be absent)");
        }
      }
      return;
    }
    if (d.discovery == DdsOptions::Discovery::kPeers && d.initial_peers.empty()) {
      fail(section.key_at, "dds: discovery: peers needs initial_peers (the other hosts' IPv4 addresses)");
    }
    if (d.discovery == DdsOptions::Discovery::kServer && d.discovery_server.empty()) {
      fail(section.key_at, "dds: discovery: server needs discovery_server (ip:port)");
    }
    dds_ = std::make_pair(d, section.key_at);
  }

  void read_process(Context& ctx, const YAML::Node& node, const Where& list_at) {
    const Where at = position_of(node, list_at);
    const std::vector<Entry> fields = map_entries(node, at, "process", kProcessKeys);
    const Entry* name = find_entry(fields, "name");
    if (name == nullptr) fail(at, "a process needs a 'name'");
    const Value nv = read_value(name->value, name->value_at, ctx.subst);
    LaunchProcess p;
    p.name = as_string(nv, "process name");
    if (!is_process_name(p.name)) fail(nv.at, "process name '" + p.name + "' must be letters, digits and '_'");
    if (const auto it = process_names_.find(p.name); it != process_names_.end()) {
      fail(nv.at, "duplicate process name '" + p.name + "' (first declared at " + location(it->second) + ")");
    }
    process_names_.emplace(p.name, nv.at);
    p.container.process_name = p.name;
    const Entry* components = nullptr;
    for (const Entry& e : fields) {
      if (e.key == "components") components = &e;
      if (e.key == "components" || e.key == "name") continue;
      const Value v = read_value(e.value, e.value_at, ctx.subst);
      if (e.key == "threads") {
        p.container.threads = static_cast<std::size_t>(as_int(v, "threads", 1, 1024));
      } else if (e.key == "use_sim_time") {
        p.container.use_sim_time = as_bool(v, "use_sim_time");
      } else if (e.key == "diagnostics_period_s") {
        p.container.diagnostics_period_s = as_double(v, "diagnostics_period_s", 0.0);
      } else if (e.key == "respawn") {
        p.respawn = as_bool(v, "respawn");
      } else if (e.key == "required") {
        p.required = as_bool(v, "required");
      } else if (e.key == "respawn_delay_s") {
        p.respawn_delay_s = as_double(v, "respawn_delay_s", 0.0);
        if (!(p.respawn_delay_s > 0.0)) fail(v.at, "respawn_delay_s must be > 0, got " + v.text);
      } else if (e.key == "max_respawns") {
        p.max_respawns = static_cast<int>(as_int(v, "max_respawns", 0, 1000000));
      }
    }
    if (components == nullptr || components->value.IsNull()) {
      fail(nv.at, "process '" + p.name + "' needs a 'components:' list");
    }
    if (!components->value.IsSequence() || components->value.size() == 0) {
      fail(components->value_at, "components of process '" + p.name + "' must be a non-empty list");
    }
    for (const YAML::Node& c : components->value) {
      p.components.push_back(read_component(ctx, c, components->value_at));
    }
    out_.processes.push_back(std::move(p));
  }

  std::vector<std::string> class_names() const {
    std::vector<std::string> names;
    for (const ComponentClass* c : registry_.all()) names.push_back(c->name);
    std::sort(names.begin(), names.end());
    return names;
  }

  std::string available_classes() const {
    const std::vector<std::string> names = class_names();
    if (names.empty()) return "no component classes are registered: are the component libraries loaded?";
    return "available: " + join(names);
  }

  LaunchComponent read_component(Context& ctx, const YAML::Node& node, const Where& list_at) {
    const Where at = position_of(node, list_at);
    const std::vector<Entry> fields = map_entries(node, at, "component", kComponentKeys);
    const auto value = [&](const char* key) -> std::optional<Value> {
      const Entry* e = find_entry(fields, key);
      if (e == nullptr) return std::nullopt;
      return read_value(e->value, e->value_at, ctx.subst);
    };
    LaunchComponent c;
    c.file = ctx.file.path;
    c.line = at.line;
    c.column = at.column;

    const std::optional<Value> cls_v = value("class");
    if (!cls_v) fail(at, "a component needs a 'class' (" + available_classes() + ")");
    c.class_name = as_string(*cls_v, "class");
    const ComponentClass* cls = registry_.find(c.class_name);
    if (cls == nullptr) {
      fail(cls_v->at, "unknown component class '" + c.class_name + "'" + did_you_mean(c.class_name, class_names()) +
                          " (" + available_classes() + ")");
    }
    c.class_name = cls->name;  // as registered ("::a::B" finds "a::B")

    ComponentOptions& o = c.options;
    const std::optional<Value> name_v = value("name");
    if (!name_v) fail(at, "a component needs a 'name'");
    o.name = as_string(*name_v, "name");
    if (!is_identifier(o.name)) {
      fail(name_v->at, "component name '" + o.name + "' must be letters, digits and '_', not starting with a digit");
    }
    if (const std::optional<Value> ns_v = value("namespace")) {
      std::string error;
      o.ns = normalize_namespace(as_string(*ns_v, "namespace"), error);
      if (!error.empty()) fail(ns_v->at, "namespace: " + error);
    }
    const std::string full_name = (o.ns == "/" ? "/" : o.ns + "/") + o.name;
    if (const auto it = component_names_.find(full_name); it != component_names_.end()) {
      fail(name_v->at, "duplicate component name '" + full_name + "' (first declared at " + location(it->second) + ")");
    }
    component_names_.emplace(full_name, name_v->at);

    std::map<std::string, ParamValue> params;
    std::map<std::string, ValueOrigin> origins;  // where each value was set, for the cross-field checks
    if (const std::optional<Value> files = value("parameter_files")) {
      std::vector<Value> items = files->kind == Value::Kind::kSequence ? files->items : std::vector<Value>{*files};
      for (const Value& item : items) read_parameter_file(ctx, item, *cls, params, origins);
    }
    if (const Entry* e = find_entry(fields, "parameters")) {
      std::map<std::string, Where> inline_at;
      read_parameters(e->value, e->value_at, "parameters", *cls, ctx.subst, params, &inline_at);
      for (const auto& [key, w] : inline_at) origins[key] = ValueOrigin{w, {}};
    }
    for (const ParamDescriptor& d : cls->parameters.params()) {  // declaration order
      if (const auto it = params.find(d.name); it != params.end()) o.parameters.emplace_back(d.name, it->second);
    }
    if (auto failure = cls->parameters.first_failure(o.parameters)) {
      const auto it = origins.find(failure->first);
      const std::string message = "parameter '" + failure->first + "' of " + cls->name + ": " + failure->second;
      if (it == origins.end()) fail(at, message + " (with its default value; set it in this component's parameters)");
      throw LaunchError(it->second.at.file, it->second.at.line, it->second.at.column, message + it->second.note);
    }

    if (const Entry* e = find_entry(fields, "remap")) {
      for (const Entry& r : map_entries(e->value, e->value_at, "remap", {})) {
        const std::string from = topic(ctx.subst.apply(r.key, r.key_at), o.ns, r.key_at, "remap");
        const std::string to = topic(as_string(read_value(r.value, r.value_at, ctx.subst), "remap target"), o.ns,
                                     r.value_at, "remap target");
        if (!o.remaps.emplace(from, to).second) fail(r.key_at, "remap: '" + from + "' is remapped twice");
      }
    }
    if (const Entry* e = find_entry(fields, "qos")) {
      for (const Entry& q : map_entries(e->value, e->value_at, "qos", {})) {
        std::string name = topic(ctx.subst.apply(q.key, q.key_at), o.ns, q.key_at, "qos");
        if (const auto it = o.remaps.find(name); it != o.remaps.end()) name = it->second;  // stored by the name in use
        if (!o.qos_overrides.emplace(name, read_qos(ctx, q, name)).second) {
          fail(q.key_at, "qos: '" + name + "' is given twice (before and after remapping?)");
        }
      }
    }
    if (const std::optional<Value> v = value("on_exception")) {
      const std::string s = as_choice(*v, "on_exception", {"continue", "stop_component", "exit_process"});
      o.on_exception = s == "exit_process"     ? ExceptionPolicy::kExitProcess
                       : s == "stop_component" ? ExceptionPolicy::kStopComponent
                                               : ExceptionPolicy::kContinue;
    }
    if (const std::optional<Value> v = value("concurrency")) {
      o.reentrant = as_choice(*v, "concurrency", {"exclusive", "reentrant"}) == "reentrant";
    }
    return c;
  }

  static std::string topic(const std::string& name, const std::string& ns, const Where& at, const std::string& what) {
    std::string error;
    std::string full = resolve_name(name, ns, error);
    if (!error.empty()) fail(at, what + ": '" + name + "': " + error);
    return full;
  }

  Qos read_qos(const Context& ctx, const Entry& entry, const std::string& topic_name) {
    const std::string what = "qos of " + topic_name;
    const Value whole = read_value(entry.value, entry.value_at, ctx.subst);
    if (whole.kind == Value::Kind::kScalar) return profile(whole, what);  // `/topic: sensor_data`
    const std::vector<Entry> fields = map_entries(entry.value, entry.value_at, what, kQosKeys);
    Qos q = Qos::reliable();
    if (const Entry* p = find_entry(fields, "profile")) q = profile(read_value(p->value, p->value_at, ctx.subst), what);
    for (const Entry& e : fields) {
      if (e.key == "profile") continue;
      const Value v = read_value(e.value, e.value_at, ctx.subst);
      const std::string field = what + ": " + e.key;
      if (e.key == "depth") {
        q.depth = static_cast<std::size_t>(as_int(v, field, 1, 1000000));
      } else if (e.key == "reliability") {
        q.reliability = as_choice(v, field, {"reliable", "best_effort"}) == "reliable" ? Qos::Reliability::kReliable
                                                                                      : Qos::Reliability::kBestEffort;
      } else if (e.key == "history") {
        q.history = as_choice(v, field, {"keep_last", "keep_all"}) == "keep_last" ? Qos::History::kKeepLast
                                                                                 : Qos::History::kKeepAll;
      } else if (e.key == "durability") {
        q.durability = as_choice(v, field, {"volatile", "transient_local"}) == "volatile"
                           ? Qos::Durability::kVolatile
                           : Qos::Durability::kTransientLocal;
      } else if (e.key == "deadline_s") {
        const double s = as_double(v, field, 0.0);
        if (!(s > 0.0)) fail(v.at, field + " must be > 0, got " + v.text);
        q.deadline_s = s;
      }
    }
    return q;
  }

  static Qos profile(const Value& v, const std::string& what) {
    const std::string name = as_string(v, what + ": profile");
    try {
      return Qos::profile(name);
    } catch (const std::invalid_argument&) {
      fail(v.at, what + ": unknown QoS profile '" + name + "'" + did_you_mean(name, kQosProfiles) +
                     " (allowed: " + join(kQosProfiles) + ")");
    }
  }

  /// Where a parameter value was set: the place, and for a parameter file the launch file line that read it.
  struct ValueOrigin {
    Where at;
    std::string note;  ///< "" or "\n  read for launch.yaml:line:column"
  };

  void read_parameter_file(Context& ctx, const Value& item, const ComponentClass& cls,
                           std::map<std::string, ParamValue>& params, std::map<std::string, ValueOrigin>& origins) {
    const std::string rel = as_string(item, "parameter_files");
    std::string shown;
    if (fs::path(rel).is_absolute()) {
      shown = fs::path(rel).lexically_normal().string();
    } else {
      if (!ctx.root_absolute) find_root(ctx, item.at, rel);
      shown = (ctx.root_shown / rel).lexically_normal().string();
    }
    std::error_code ec;
    if (!fs::is_regular_file(shown, ec)) {
      fail(item.at, "parameter file '" + shown + "' does not exist" +
                        (fs::path(rel).is_absolute() ? std::string()
                                                     : " (relative paths start at " + ctx.root_absolute->string() +
                                                           ", the first directory above " + ctx.file.path +
                                                           " that holds config/)"));
    }
    const std::string key = absolute_path(shown).string();
    auto it = parameter_files_.find(key);
    if (it == parameter_files_.end()) {
      it = parameter_files_.emplace(key, read_yaml_file(shown, "parameter file")).first;
    }
    const std::string note = "\n  read for " + location(item.at);
    std::map<std::string, Where> file_at;
    try {
      read_parameters(it->second, Where{shown, 1, 1}, "parameter file " + shown, cls, ctx.subst, params, &file_at);
    } catch (const LaunchError& e) {
      throw LaunchError(e.file(), e.line(), e.column(), e.message() + note);
    }
    for (const auto& [name, w] : file_at) origins[name] = ValueOrigin{w, note};
  }

  // The repository root: the first directory at or above the launch file's that holds config/.
  static void find_root(Context& ctx, const Where& at, const std::string& rel) {
    fs::path dir = ctx.file.absolute.parent_path();
    fs::path shown = fs::path(ctx.file.path).parent_path();
    std::error_code ec;
    while (true) {
      if (fs::is_directory(dir / "config", ec)) {
        ctx.root_absolute = dir;
        ctx.root_shown = shown.empty() ? fs::path(".") : shown;
        return;
      }
      if (dir == dir.root_path() || dir.empty()) break;
      dir = dir.parent_path();
      shown = shown.empty() ? fs::path("..") : shown / "..";
    }
    fail(at, "cannot place parameter file '" + rel + "': no directory above " + ctx.file.path +
                 " holds a config/ folder (give an absolute path)");
  }

  const ComponentRegistry& registry_;
  LaunchDescription out_;
  std::vector<std::pair<fs::path, std::string>> stack_;  ///< files being read: canonical path, shown path
  std::optional<std::pair<DdsOptions, Where>> dds_;
  std::optional<std::pair<bool, Where>> strict_;
  std::map<std::string, Where> process_names_;
  std::map<std::string, Where> component_names_;
  std::map<std::string, YAML::Node> parameter_files_;
};

}  // namespace

LaunchDescription load_launch_file(const std::string& path, const std::vector<std::string>& overrides,
                                   const ComponentRegistry& registry) {
  return Loader(registry).load(path, overrides);
}

}  // namespace cornfusion::runtime
