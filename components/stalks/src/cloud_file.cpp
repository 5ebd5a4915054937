// Readers of PCD, PLY and text point clouds; what is read and how: cloud_file.hpp.
#include "cornfusion/stalks/cloud_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "cornfusion/stalks/error.hpp"

namespace cornfusion::stalks {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void bad(const std::string& path, const std::string& why) {
  throw StalksError(StalksErrorCode::kBadFormat, path + ": " + why);
}

std::string read_all(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw StalksError(StalksErrorCode::kFileNotFound, path + ": no such file");
  if (fs::is_directory(st)) throw StalksError(StalksErrorCode::kUnreadableFile, path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw StalksError(StalksErrorCode::kUnreadableFile, path + ": cannot open (" + std::strerror(errno) + ")");
  }
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw StalksError(StalksErrorCode::kUnreadableFile, path + ": read error");
  return s.str();
}

/// Splits on whitespace (and commas / semicolons when `commas`).
std::vector<std::string> words_of(const std::string& line, bool commas) {
  std::vector<std::string> out;
  std::string w;
  for (char c : line) {
    const bool sep = std::isspace(static_cast<unsigned char>(c)) != 0 || (commas && (c == ',' || c == ';'));
    if (sep) {
      if (!w.empty()) out.push_back(std::move(w));
      w.clear();
    } else {
      w.push_back(c);
    }
  }
  if (!w.empty()) out.push_back(std::move(w));
  return out;
}

/// A number in text form (strtod: also "nan", "inf"); false if the word is not one.
bool parse_number(const std::string& w, double& v) {
  char* end = nullptr;
  errno = 0;
  v = std::strtod(w.c_str(), &end);
  return end != w.c_str() && *end == '\0';
}

std::int64_t to_label(double v, const std::string& path, const std::string& where) {
  if (!std::isfinite(v) || v != std::floor(v) || std::fabs(v) > 9.0e15) {
    bad(path, where + ": label " + std::to_string(v) + " is not an integer");
  }
  return static_cast<std::int64_t>(v);
}

/// Line-by-line access with line numbers, over a buffer.
class Lines {
 public:
  explicit Lines(const std::string& text, std::size_t pos = 0) : text_(text), pos_(pos) {}
  bool next(std::string& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t nl = text_.find('\n', pos_);
    const std::size_t end = nl == std::string::npos ? text_.size() : nl;
    line.assign(text_, pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos_ = nl == std::string::npos ? text_.size() : nl + 1;
    ++number_;
    return true;
  }
  std::size_t number() const noexcept { return number_; }
  std::size_t pos() const noexcept { return pos_; }

 private:
  const std::string& text_;
  std::size_t pos_;
  std::size_t number_ = 0;
};

// ---- binary scalars ----------------------------------------------------------------------------------

enum class Scalar { kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };

std::size_t size_of(Scalar s) {
  switch (s) {
    case Scalar::kI8: case Scalar::kU8: return 1;
    case Scalar::kI16: case Scalar::kU16: return 2;
    case Scalar::kI32: case Scalar::kU32: case Scalar::kF32: return 4;
    case Scalar::kF64: return 8;
  }
  return 0;
}

template <typename T>
T load(const char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

double load_scalar(const char* p, Scalar s, bool swap) {
  switch (s) {
    case Scalar::kI8: return static_cast<double>(load<std::int8_t>(p, false));
    case Scalar::kU8: return static_cast<double>(load<std::uint8_t>(p, false));
    case Scalar::kI16: return static_cast<double>(load<std::int16_t>(p, swap));
    case Scalar::kU16: return static_cast<double>(load<std::uint16_t>(p, swap));
    case Scalar::kI32: return static_cast<double>(load<std::int32_t>(p, swap));
    case Scalar::kU32: return static_cast<double>(load<std::uint32_t>(p, swap));
    case Scalar::kF32: return static_cast<double>(load<float>(p, swap));
    case Scalar::kF64: return load<double>(p, swap);
  }
  return 0.0;
}

bool host_is_little_endian() {
  const std::uint16_t one = 1;
  unsigned char b[2];
  std::memcpy(b, &one, 2);
  return b[0] == 1;
}

// ---- PCD ---------------------------------------------------------------------------------------------

bool looks_like_pcd(const std::string& text) {
  Lines lines(text);
  std::string line;
  while (lines.next(line)) {
    const auto w = words_of(line, false);
    if (w.empty()) continue;
    if (w[0].rfind("#", 0) == 0) {
      if (line.find(".PCD") != std::string::npos) return true;
      continue;
    }
    return w[0] == "VERSION" || w[0] == "FIELDS";
  }
  return false;
}

LabelledCloud read_pcd(const std::string& path, const std::string& text) {
  std::vector<std::string> fields, types;
  std::vector<std::size_t> sizes, counts;
  std::size_t width = 0, height = 1, points = 0;
  bool have_points = false;
  std::string data;
  Lines lines(text);
  std::string line;
  auto number = [&](const std::string& w, const std::string& key) {
    double v = 0.0;
    if (!parse_number(w, v) || v < 0.0 || v != std::floor(v) || v > 1e12) {
      bad(path, "line " + std::to_string(lines.number()) + ": " + key + " '" + w + "' is not a count");
    }
    return static_cast<std::size_t>(v);
  };
  while (data.empty() && lines.next(line)) {
    const auto w = words_of(line, false);
    if (w.empty() || w[0][0] == '#') continue;
    const std::string& key = w[0];
    const std::vector<std::string> rest(w.begin() + 1, w.end());
    if (key == "FIELDS") {
      fields = rest;
    } else if (key == "SIZE") {
      for (const auto& s : rest) sizes.push_back(number(s, key));
    } else if (key == "TYPE") {
      types = rest;
    } else if (key == "COUNT") {
      for (const auto& s : rest) counts.push_back(number(s, key));
    } else if (key == "WIDTH" && rest.size() == 1) {
      width = number(rest[0], key);
    } else if (key == "HEIGHT" && rest.size() == 1) {
      height = number(rest[0], key);
    } else if (key == "POINTS" && rest.size() == 1) {
      points = number(rest[0], key);
      have_points = true;
    } else if (key == "DATA" && rest.size() == 1) {
      data = rest[0];
    } else if (key != "VERSION" && key != "VIEWPOINT") {
      bad(path, "line " + std::to_string(lines.number()) + ": unknown PCD header line '" + line + "'");
    }
  }
  if (data.empty()) bad(path, "PCD header without a DATA line");
  if (!have_points) points = width * height;
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (fields.empty() || sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size()) {
    bad(path, "PCD header: FIELDS, SIZE, TYPE and COUNT must have one entry per field");
  }
  // Column (ascii) / byte offset (binary) of each field's first element.
  std::vector<std::size_t> column(fields.size()), offset(fields.size());
  std::vector<Scalar> scalar(fields.size());
  std::size_t columns = 0, point_step = 0;
  for (std::size_t f = 0; f < fields.size(); ++f) {
    column[f] = columns;
    offset[f] = point_step;
    columns += counts[f];
    point_step += counts[f] * sizes[f];
    const std::string& t = types[f];
    const std::size_t s = sizes[f];
    if (t == "F" && s == 4) scalar[f] = Scalar::kF32;
    else if (t == "F" && s == 8) scalar[f] = Scalar::kF64;
    else if (t == "I" && s == 1) scalar[f] = Scalar::kI8;
    else if (t == "I" && s == 2) scalar[f] = Scalar::kI16;
    else if (t == "I" && s == 4) scalar[f] = Scalar::kI32;
    else if (t == "U" && s == 1) scalar[f] = Scalar::kU8;
    else if (t == "U" && s == 2) scalar[f] = Scalar::kU16;
    else if (t == "U" && s == 4) scalar[f] = Scalar::kU32;
    else if (t == "I" && s == 8) scalar[f] = Scalar::kF64;  // marked below: not read as a value
    else if (t == "U" && s == 8) scalar[f] = Scalar::kF64;
    else bad(path, "PCD field '" + fields[f] + "': unsupported TYPE " + t + " SIZE " + std::to_string(s));
  }
  auto find = [&](const char* name) -> long {
    const auto it = std::find(fields.begin(), fields.end(), name);
    return it == fields.end() ? -1 : static_cast<long>(it - fields.begin());
  };
  const long fx = find("x"), fy = find("y"), fz = find("z"), fl = find("label");
  if (fx < 0 || fy < 0 || fz < 0) bad(path, "PCD without x, y and z fields");
  for (long f : {fx, fy, fz, fl}) {
    if (f >= 0 && sizes[static_cast<std::size_t>(f)] == 8 && types[static_cast<std::size_t>(f)] != "F") {
      bad(path, "PCD field '" + fields[static_cast<std::size_t>(f)] + "': 64-bit integers are not read");
    }
  }

  LabelledCloud cloud;
  cloud.points.reserve(points);
  if (fl >= 0) cloud.labels.reserve(points);
  const auto ix = static_cast<std::size_t>(fx), iy = static_cast<std::size_t>(fy), iz = static_cast<std::size_t>(fz);
  if (data == "ascii") {
    cloud.format = "pcd ascii";
    while (cloud.points.size() < points && lines.next(line)) {
      const auto w = words_of(line, false);
      if (w.empty()) continue;
      const std::string where = "line " + std::to_string(lines.number());
      if (w.size() != columns) bad(path, where + ": " + std::to_string(w.size()) + " values, the header has " +
                                             std::to_string(columns));
      double v[3], lab = 0.0;
      const std::size_t cols[3] = {column[ix], column[iy], column[iz]};
      for (int k = 0; k < 3; ++k) {
        if (!parse_number(w[cols[k]], v[k])) bad(path, where + ": '" + w[cols[k]] + "' is not a number");
      }
      cloud.points.emplace_back(v[0], v[1], v[2]);
      if (fl >= 0) {
        const std::string& lw = w[column[static_cast<std::size_t>(fl)]];
        if (!parse_number(lw, lab)) bad(path, where + ": label '" + lw + "' is not a number");
        cloud.labels.push_back(to_label(lab, path, where));
      }
    }
    if (cloud.points.size() < points) {
      bad(path, "PCD promises " + std::to_string(points) + " points, the file holds " + std::to_string(cloud.points.size()));
    }
  } else if (data == "binary") {
    cloud.format = "pcd binary";
    const std::size_t start = lines.pos();
    if (point_step == 0 || (text.size() - start) / point_step < points) {
      bad(path, "PCD binary data truncated: " + std::to_string(points) + " points of " + std::to_string(point_step) +
                    " bytes need " + std::to_string(points * point_step) + " bytes, " + std::to_string(text.size() - start) +
                    " present");
    }
    const bool swap = !host_is_little_endian();
    for (std::size_t i = 0; i < points; ++i) {
      const char* rec = text.data() + start + i * point_step;
      cloud.points.emplace_back(load_scalar(rec + offset[ix], scalar[ix], swap), load_scalar(rec + offset[iy], scalar[iy], swap),
                                load_scalar(rec + offset[iz], scalar[iz], swap));
      if (fl >= 0) {
        const auto f = static_cast<std::size_t>(fl);
        cloud.labels.push_back(to_label(load_scalar(rec + offset[f], scalar[f], swap), path, "point " + std::to_string(i)));
      }
    }
  } else if (data == "binary_compressed") {
    throw StalksError(StalksErrorCode::kUnsupportedFormat,
                      path + ": PCD binary_compressed is not read; convert it to ascii or binary first "
                             "(e.g. pcl_convert_pcd_ascii_binary FILE OUT 1)");
  } else {
    bad(path, "PCD DATA '" + data + "' is none of ascii, binary, binary_compressed");
  }
  return cloud;
}

// ---- PLY ---------------------------------------------------------------------------------------------

struct PlyProperty {
  std::string name;
  Scalar type = Scalar::kF32;
  bool list = false;
  Scalar count_type = Scalar::kU8;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

bool ply_scalar(const std::string& t, Scalar& s) {
  if (t == "char" || t == "int8") s = Scalar::kI8;
  else if (t == "uchar" || t == "uint8") s = Scalar::kU8;
  else if (t == "short" || t == "int16") s = Scalar::kI16;
  else if (t == "ushort" || t == "uint16") s = Scalar::kU16;
  else if (t == "int" || t == "int32") s = Scalar::kI32;
  else if (t == "uint" || t == "uint32") s = Scalar::kU32;
  else if (t == "float" || t == "float32") s = Scalar::kF32;
  else if (t == "double" || t == "float64") s = Scalar::kF64;
  else return false;
  return true;
}

bool is_label_name(const std::string& n) {
  return n == "label" || n == "scalar_label" || n == "class" || n == "classification";
}

LabelledCloud read_ply(const std::string& path, const std::string& text) {
  Lines lines(text);
  std::string line, format;
  std::vector<PlyElement> elements;
  bool header_done = false;
  lines.next(line);  // "ply"
  while (!header_done && lines.next(line)) {
    const auto w = words_of(line, false);
    const std::string where = "line " + std::to_string(lines.number());
    if (w.empty()) continue;
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "format" && w.size() >= 2) {
      format = w[1];
    } else if (w[0] == "element" && w.size() == 3) {
      double n = 0.0;
      if (!parse_number(w[2], n) || n < 0.0 || n != std::floor(n) || n > 1e12) bad(path, where + ": bad element count");
      elements.push_back({w[1], static_cast<std::size_t>(n), {}});
    } else if (w[0] == "property" && !elements.empty()) {
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        p.list = true;
        if (!ply_scalar(w[2], p.count_type) || !ply_scalar(w[3], p.type)) bad(path, where + ": bad list property types");
        p.name = w[4];
      } else if (w.size() == 3) {
        if (!ply_scalar(w[1], p.type)) bad(path, where + ": unknown property type '" + w[1] + "'");
        p.name = w[2];
      } else {
        bad(path, where + ": malformed property line");
      }
      elements.back().properties.push_back(p);
    } else if (w[0] == "end_header") {
      header_done = true;
    } else {
      bad(path, where + ": unknown PLY header line '" + line + "'");
    }
  }
  if (!header_done) bad(path, "PLY header without end_header");
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") {
    bad(path, "PLY format '" + format + "' is none of ascii, binary_little_endian, binary_big_endian");
  }
  const auto vertex_it = std::find_if(elements.begin(), elements.end(), [](const PlyElement& e) { return e.name == "vertex"; });
  if (vertex_it == elements.end()) bad(path, "PLY without a vertex element");
  long px = -1, py = -1, pz = -1, pl = -1;
  for (std::size_t k = 0; k < vertex_it->properties.size(); ++k) {
    const PlyProperty& p = vertex_it->properties[k];
    if (p.list) continue;
    if (p.name == "x") px = static_cast<long>(k);
    if (p.name == "y") py = static_cast<long>(k);
    if (p.name == "z") pz = static_cast<long>(k);
    if (pl < 0 && is_label_name(p.name)) pl = static_cast<long>(k);
  }
  if (px < 0 || py < 0 || pz < 0) bad(path, "PLY vertex element without x, y and z");

  LabelledCloud cloud;
  cloud.format = "ply " + format;
  cloud.points.reserve(vertex_it->count);
  std::vector<double> values;
  auto store = [&](const std::vector<double>& v, const std::string& where) {
    cloud.points.emplace_back(v[static_cast<std::size_t>(px)], v[static_cast<std::size_t>(py)], v[static_cast<std::size_t>(pz)]);
    if (pl >= 0) cloud.labels.push_back(to_label(v[static_cast<std::size_t>(pl)], path, where));
  };
  if (format == "ascii") {
    for (const PlyElement& e : elements) {
      for (std::size_t i = 0; i < e.count; ++i) {
        if (!lines.next(line)) bad(path, "PLY ascii data ends inside element '" + e.name + "'");
        const auto w = words_of(line, false);
        const std::string where = "line " + std::to_string(lines.number());
        values.assign(e.properties.size(), 0.0);
        std::size_t at = 0;
        for (std::size_t k = 0; k < e.properties.size(); ++k) {
          double v = 0.0;
          if (at >= w.size() || !parse_number(w[at], v)) bad(path, where + ": too few or non-numeric values");
          ++at;
          if (e.properties[k].list) {
            if (v < 0.0 || v != std::floor(v)) bad(path, where + ": bad list length");
            at += static_cast<std::size_t>(v);
            if (at > w.size()) bad(path, where + ": list longer than the line");
          } else {
            values[k] = v;
          }
        }
        if (&e == &*vertex_it) store(values, where);
      }
      if (&e == &*vertex_it) break;
    }
  } else {
    const bool swap = (format == "binary_little_endian") != host_is_little_endian();
    std::size_t pos = lines.pos();
    for (const PlyElement& e : elements) {
      for (std::size_t i = 0; i < e.count; ++i) {
        values.assign(e.properties.size(), 0.0);
        for (std::size_t k = 0; k < e.properties.size(); ++k) {
          const PlyProperty& p = e.properties[k];
          if (p.list) {
            if (text.size() - pos < size_of(p.count_type)) bad(path, "PLY binary data truncated at byte " + std::to_string(pos));
            const double n = load_scalar(text.data() + pos, p.count_type, swap);
            pos += size_of(p.count_type);
            if (n < 0.0) bad(path, "negative list length at byte " + std::to_string(pos));
            const auto bytes = static_cast<std::size_t>(n) * size_of(p.type);
            if (text.size() - pos < bytes) bad(path, "PLY binary data truncated at byte " + std::to_string(pos));
            pos += bytes;
          } else {
            if (text.size() - pos < size_of(p.type)) {
              bad(path, "PLY binary data truncated at byte " + std::to_string(pos) + " (element '" + e.name + "' " +
                            std::to_string(i) + " of " + std::to_string(e.count) + ")");
            }
            values[k] = load_scalar(text.data() + pos, p.type, swap);
            pos += size_of(p.type);
          }
        }
        if (&e == &*vertex_it) store(values, "vertex " + std::to_string(i));
      }
      if (&e == &*vertex_it) break;
    }
  }
  return cloud;
}

// ---- text --------------------------------------------------------------------------------------------

LabelledCloud read_text(const std::string& path, const std::string& text) {
  LabelledCloud cloud;
  cloud.format = "text";
  Lines lines(text);
  std::string line;
  std::size_t columns = 0;
  while (lines.next(line)) {
    const auto w = words_of(line, true);
    if (w.empty() || w[0].rfind("#", 0) == 0 || w[0].rfind("//", 0) == 0) continue;
    const std::string where = "line " + std::to_string(lines.number());
    if (columns == 0) {
      columns = w.size();
      if (columns < 3) bad(path, where + ": " + std::to_string(columns) + " values; a text cloud needs x y z [label]");
    } else if (w.size() != columns) {
      bad(path, where + ": " + std::to_string(w.size()) + " values, the first point had " + std::to_string(columns));
    }
    double v[3];
    for (std::size_t k = 0; k < 3; ++k) {
      if (!parse_number(w[k], v[k])) bad(path, where + ": '" + w[k] + "' is not a number");
    }
    cloud.points.emplace_back(v[0], v[1], v[2]);
    const std::size_t label_column = columns == 4 ? 3 : columns == 7 ? 6 : 0;
    if (label_column != 0) {
      double lab = 0.0;
      if (!parse_number(w[label_column], lab)) bad(path, where + ": label '" + w[label_column] + "' is not a number");
      cloud.labels.push_back(to_label(lab, path, where));
    }
  }
  return cloud;
}

}  // namespace

LabelledCloud read_cloud_file(const std::string& path) {
  const std::string text = read_all(path);
  if (text.rfind("ply\n", 0) == 0 || text.rfind("ply\r\n", 0) == 0) return read_ply(path, text);
  if (looks_like_pcd(text)) return read_pcd(path, text);
  if (text.find('\0') != std::string::npos) bad(path, "binary content that is neither PLY nor PCD");
  return read_text(path, text);
}

void write_text_cloud(const std::string& path, const LabelledCloud& cloud) {
  std::ofstream out(path);
  if (!out) throw StalksError(StalksErrorCode::kUnreadableFile, path + ": cannot write");
  out << std::setprecision(17);
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const auto& p = cloud.points[i];
    out << p.x() << ' ' << p.y() << ' ' << p.z();
    if (!cloud.labels.empty()) out << ' ' << cloud.labels[i];
    out << '\n';
  }
  if (!out) throw StalksError(StalksErrorCode::kUnreadableFile, path + ": write error");
}

}  // namespace cornfusion::stalks
