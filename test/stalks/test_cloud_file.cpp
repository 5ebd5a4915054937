// Point cloud files (cornfusion/stalks/cloud_file.hpp): PCD ascii / binary, PLY ascii / binary
// little- and big-endian (with faces after and before the vertices), text with 3, 4, 6 and 7
// columns; every error path with its code.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cornfusion/stalks/cloud_file.hpp"
#include "cornfusion/stalks/error.hpp"

namespace st = cornfusion::stalks;
namespace fs = std::filesystem;
using Eigen::Vector3d;

namespace {

class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "cornfusion_stalks_io_XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name, const std::string& content) const {
    const fs::path p = path_ / name;
    std::ofstream(p, std::ios::binary) << content;
    return p.string();
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

template <typename T>
void put(std::string& s, T v, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

const std::vector<Vector3d> kPoints = {{0.5, -1.25, 2.0}, {1e-3, 3.0, -0.75}, {10.0, 0.0, 0.125}};
const std::vector<std::int64_t> kLabels = {1, 7, 1};

void expect_cloud(const st::LabelledCloud& c, bool labels, const std::string& format) {
  EXPECT_EQ(c.format, format);
  ASSERT_EQ(c.points.size(), kPoints.size());
  for (std::size_t i = 0; i < kPoints.size(); ++i) EXPECT_TRUE(c.points[i].isApprox(kPoints[i], 1e-7)) << i;
  if (labels) {
    EXPECT_EQ(c.labels, kLabels);
  } else {
    EXPECT_TRUE(c.labels.empty());
  }
}

st::StalksErrorCode code_of(const std::string& path) {
  try {
    st::read_cloud_file(path);
  } catch (const st::StalksError& e) {
    return e.code();
  }
  ADD_FAILURE() << path << ": no exception";
  return st::StalksErrorCode::kInvalidParameter;
}

std::string pcd_header(const std::string& data, std::size_t n) {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\n"
         "COUNT 1 1 1 1\nWIDTH " + std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(n) + "\nDATA " + data + "\n";
}

std::string ply_header(const std::string& format, bool faces_first) {
  std::string faces = "element face 1\nproperty list uchar int vertex_indices\n";
  std::string vertices =
      "element vertex 3\nproperty double x\nproperty float y\nproperty float z\nproperty uchar red\nproperty int label\n";
  return "ply\nformat " + format + " 1.0\ncomment made by test_cloud_file\n" + (faces_first ? faces + vertices : vertices + faces) +
         "end_header\n";
}

}  // namespace

TEST(CloudFile, TextWithAndWithoutLabels) {
  TempDir d;
  expect_cloud(st::read_cloud_file(d.file("a.txt", "# comment\n0.5 -1.25 2\n0.001 3 -0.75\n\n10 0 0.125\n")), false, "text");
  expect_cloud(st::read_cloud_file(d.file("b.xyz", "0.5 -1.25 2 1\r\n0.001 3 -0.75 7\r\n10 0 0.125 1\r\n")), true, "text");
  expect_cloud(st::read_cloud_file(d.file("c.txt", "0.5,-1.25,2,9,9,9\n0.001,3,-0.75,9,9,9\n10,0,0.125,9,9,9\n")), false, "text");
  expect_cloud(st::read_cloud_file(d.file("d.txt", "0.5 -1.25 2 9 9 9 1\n0.001 3 -0.75 9 9 9 7\n10 0 0.125 9 9 9 1\n")), true,
               "text");
}

TEST(CloudFile, TextRoundTripIsExact) {
  TempDir d;
  st::LabelledCloud c;
  c.points = {{0.1, 1.0 / 3.0, -2e-17}, {1e10, -0.3, 5.5}};
  c.labels = {3, -4};
  const std::string path = (d.path() / "rt.txt").string();
  st::write_text_cloud(path, c);
  const st::LabelledCloud back = st::read_cloud_file(path);
  ASSERT_EQ(back.points.size(), 2u);
  EXPECT_EQ(back.points[0], c.points[0]);
  EXPECT_EQ(back.points[1], c.points[1]);
  EXPECT_EQ(back.labels, c.labels);
}

TEST(CloudFile, PcdAsciiAndBinary) {
  TempDir d;
  expect_cloud(st::read_cloud_file(d.file("a.pcd", pcd_header("ascii", 3) + "0.5 -1.25 2 1\n0.001 3 -0.75 7\n10 0 0.125 1\n")),
               true, "pcd ascii");
  std::string bin = pcd_header("binary", 3);
  for (std::size_t i = 0; i < 3; ++i) {
    put(bin, static_cast<float>(kPoints[i].x()));
    put(bin, static_cast<float>(kPoints[i].y()));
    put(bin, static_cast<float>(kPoints[i].z()));
    put(bin, static_cast<std::uint32_t>(kLabels[i]));
  }
  expect_cloud(st::read_cloud_file(d.file("b.pcd", bin)), true, "pcd binary");
  // Without a label field, other fields ignored, COUNT > 1 handled.
  const std::string other = "VERSION .7\nFIELDS normal x y z\nSIZE 4 8 8 8\nTYPE F F F F\nCOUNT 3 1 1 1\nWIDTH 3\nHEIGHT 1\n"
                            "DATA ascii\n0 0 1 0.5 -1.25 2\n0 0 1 0.001 3 -0.75\n0 0 1 10 0 0.125\n";
  expect_cloud(st::read_cloud_file(d.file("c.pcd", other)), false, "pcd ascii");
}

TEST(CloudFile, PlyAsciiAndBinaryBothEndians) {
  TempDir d;
  for (bool faces_first : {false, true}) {
    const std::string faces_ascii = "3 0 1 2\n";
    std::string vertices_ascii;
    for (std::size_t i = 0; i < 3; ++i) {
      vertices_ascii += std::to_string(kPoints[i].x()) + " " + std::to_string(kPoints[i].y()) + " " +
                        std::to_string(kPoints[i].z()) + " 200 " + std::to_string(kLabels[i]) + "\n";
    }
    expect_cloud(st::read_cloud_file(d.file("a.ply", ply_header("ascii", faces_first) +
                                                         (faces_first ? faces_ascii + vertices_ascii : vertices_ascii + faces_ascii))),
                 true, "ply ascii");
    for (bool big : {false, true}) {
      std::string vertices, faces;
      for (std::size_t i = 0; i < 3; ++i) {
        put(vertices, kPoints[i].x(), big);
        put(vertices, static_cast<float>(kPoints[i].y()), big);
        put(vertices, static_cast<float>(kPoints[i].z()), big);
        put(vertices, static_cast<std::uint8_t>(200), big);
        put(vertices, static_cast<std::int32_t>(kLabels[i]), big);
      }
      put(faces, static_cast<std::uint8_t>(3), big);
      for (std::int32_t k : {0, 1, 2}) put(faces, k, big);
      const std::string format = big ? "binary_big_endian" : "binary_little_endian";
      expect_cloud(st::read_cloud_file(d.file("b.ply", ply_header(format, faces_first) +
                                                           (faces_first ? faces + vertices : vertices + faces))),
                   true, "ply " + format);
    }
  }
}

TEST(CloudFile, EmptyCloudIsNotAnError) {
  TempDir d;
  EXPECT_TRUE(st::read_cloud_file(d.file("e.txt", "")).points.empty());
  EXPECT_TRUE(st::read_cloud_file(d.file("e.pcd", pcd_header("ascii", 0))).points.empty());
}

TEST(CloudFile, MissingAndUnreadableFiles) {
  TempDir d;
  EXPECT_EQ(code_of((d.path() / "none.pcd").string()), st::StalksErrorCode::kFileNotFound);
  EXPECT_EQ(code_of(d.path().string()), st::StalksErrorCode::kUnreadableFile);
}

TEST(CloudFile, MalformedContentIsBadFormat) {
  TempDir d;
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"words.txt", "hello world\n"},
      {"two_columns.txt", "1 2\n3 4\n"},
      {"ragged.txt", "1 2 3\n4 5 6 7\n"},
      {"fractional_label.txt", "1 2 3 1.5\n"},
      {"binary_junk.bin", std::string("\x01\x00\x02\x03", 4)},
      {"no_data.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n"},
      {"no_z.pcd", "VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n"},
      {"short.pcd", pcd_header("ascii", 3) + "1 2 3 1\n"},
      {"truncated.pcd", pcd_header("binary", 3) + std::string(20, '\0')},
      {"bad_type.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 3 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n"},
      {"no_end.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"},
      {"no_xyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n"},
      {"short.ply", ply_header("ascii", false) + "1 2 3 4 5\n"},
      {"truncated.ply", ply_header("binary_little_endian", false) + std::string(10, '\0')},
      {"odd_format.ply", "ply\nformat binary_middle_endian 1.0\nelement vertex 0\nend_header\n"},
  };
  for (const auto& [name, content] : bad) {
    EXPECT_EQ(code_of(d.file(name, content)), st::StalksErrorCode::kBadFormat) << name;
  }
  try {
    st::read_cloud_file(d.file("ragged2.txt", "1 2 3\n4 5 6\n7 8\n"));
  } catch (const st::StalksError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
}

TEST(CloudFile, CompressedPcdIsUnsupported) {
  TempDir d;
  EXPECT_EQ(code_of(d.file("c.pcd", pcd_header("binary_compressed", 3) + std::string(16, '\0'))),
            st::StalksErrorCode::kUnsupportedFormat);
}
