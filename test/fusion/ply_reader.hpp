// A minimal reader for the binary little-endian PLY files of ../shared/data/small_gicp: one vertex
// element whose properties are all float32 (x, y, z first). Test-only.
#pragma once

#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::fusion::test {

/// @throws std::runtime_error for a missing file or any other layout.
inline std::vector<Eigen::Vector3d> read_ply_xyz(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  std::getline(in, line);
  if (line != "ply") throw std::runtime_error(path + ": not a PLY file");
  std::size_t count = 0, props = 0;
  bool binary_le = false, in_vertex = false;
  std::vector<std::string> names;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      std::string fmt;
      ls >> fmt;
      binary_le = fmt == "binary_little_endian";
    } else if (word == "element") {
      std::string what;
      ls >> what;
      in_vertex = what == "vertex";
      if (in_vertex) ls >> count;
      else throw std::runtime_error(path + ": only a vertex element is supported");
    } else if (word == "property" && in_vertex) {
      std::string type, name;
      ls >> type >> name;
      if (type != "float" && type != "float32") throw std::runtime_error(path + ": property " + name + " is not float");
      names.push_back(name);
      ++props;
    } else if (word == "end_header") {
      break;
    }
  }
  if (!binary_le || props < 3 || names[0] != "x" || names[1] != "y" || names[2] != "z") {
    throw std::runtime_error(path + ": expected binary_little_endian float x y z ...");
  }
  std::vector<float> buf(count * props);
  in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(buf.size() * sizeof(float)));
  if (!in) throw std::runtime_error(path + ": truncated");
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    pts.emplace_back(static_cast<double>(buf[i * props]), static_cast<double>(buf[i * props + 1]),
                     static_cast<double>(buf[i * props + 2]));
  }
  return pts;
}

/// The 4 x 4 matrix of a whitespace-separated text file.
inline Eigen::Matrix4d read_matrix4(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (!(in >> M(r, c))) throw std::runtime_error(path + ": expected 16 numbers");
    }
  }
  return M;
}

}  // namespace cornfusion::fusion::test
