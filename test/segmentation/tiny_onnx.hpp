// Tiny ONNX models written from code for the segmentation tests (a minimal protobuf writer; no protobuf
// library): a YOLOv8-seg-shaped network whose head outputs are known constants, and a network without a head.
#pragma once

#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace tiny_onnx {

/// Protobuf wire-format writer.
class Pb {
 public:
  Pb& varint(uint64_t v) {
    while (v >= 0x80) {
      buf_ += static_cast<char>((v & 0x7f) | 0x80);
      v >>= 7;
    }
    buf_ += static_cast<char>(v);
    return *this;
  }
  Pb& tag(uint32_t field, uint32_t wire) { return varint((static_cast<uint64_t>(field) << 3) | wire); }
  Pb& i64(uint32_t field, int64_t v) { return tag(field, 0).varint(static_cast<uint64_t>(v)); }
  Pb& str(uint32_t field, const std::string& s) {
    tag(field, 2).varint(s.size());
    buf_ += s;
    return *this;
  }
  Pb& msg(uint32_t field, const Pb& m) { return str(field, m.buf_); }
  Pb& packed_floats(uint32_t field, const std::vector<float>& v) {
    std::string raw(v.size() * 4, '\0');
    if (!v.empty()) std::memcpy(&raw[0], v.data(), raw.size());
    return str(field, raw);
  }
  const std::string& bytes() const { return buf_; }

 private:
  std::string buf_;
};

/// ValueInfoProto of a float tensor of `shape`.
inline Pb value_info(const std::string& name, const std::vector<int64_t>& shape) {
  Pb dims;
  for (int64_t d : shape) dims.msg(1, Pb().i64(1, d));
  const Pb tensor = Pb().i64(1, 1 /*FLOAT*/).msg(2, dims);
  return Pb().str(1, name).msg(2, Pb().msg(1, tensor));
}

/// TensorProto initializer (float).
inline Pb initializer(const std::string& name, const std::vector<int64_t>& dims, const std::vector<float>& values) {
  Pb t;
  for (int64_t d : dims) t.i64(1, d);
  t.i64(2, 1 /*FLOAT*/);
  t.str(8, name);
  t.packed_floats(4, values);
  return t;
}

inline Pb ints_attribute(const std::string& name, const std::vector<int64_t>& v) {
  Pb a;
  a.str(1, name);
  for (int64_t x : v) a.i64(8, x);
  a.i64(20, 7 /*INTS*/);
  return a;
}

struct Model {
  Pb graph;
  std::vector<std::pair<std::string, std::string>> metadata;

  std::string bytes() const {
    Pb m;
    m.i64(1, 8);                                   // ir_version
    m.str(2, "cornfusion-test");                   // producer_name
    m.msg(7, graph);
    m.msg(8, Pb().str(1, "").i64(2, 13));          // opset_import: default domain, opset 13
    for (const auto& [k, v] : metadata) m.msg(14, Pb().str(1, k).str(2, v));
    return m.bytes();
  }
  void write(const std::string& path) const {
    std::ofstream out(path, std::ios::binary);
    const std::string b = bytes();
    out.write(b.data(), static_cast<std::streamsize>(b.size()));
  }
};

/// A 1x1 convolution of the input `images` [1, 3, S, S] with zero weights and bias `bias` (so its output is
/// `bias` per channel at every cell), stride `stride`: node `name` producing `output` (a graph output if
/// `graph_output`).
inline void add_constant_conv(Pb& graph, const std::string& name, const std::string& output, const std::vector<float>& bias,
                              int64_t stride, int64_t input_size, bool graph_output = true) {
  const auto cout = static_cast<int64_t>(bias.size());
  graph.msg(5, initializer(output + "_w", {cout, 3, 1, 1}, std::vector<float>(static_cast<std::size_t>(cout * 3), 0.0f)));
  graph.msg(5, initializer(output + "_b", {cout}, bias));
  Pb node;
  node.str(1, "images").str(1, output + "_w").str(1, output + "_b").str(2, output).str(3, name).str(4, "Conv");
  node.msg(5, ints_attribute("kernel_shape", {1, 1}));
  node.msg(5, ints_attribute("strides", {stride, stride}));
  graph.msg(1, node);
  const int64_t g = (input_size - 1) / stride + 1;
  if (graph_output) graph.msg(12, value_info(output, {1, cout, g, g}));
}

/// Box-distribution bias of one cell: every side's distance = 0.5 (bins 0 and 1 equal, the rest -30).
inline std::vector<float> half_cell_box_bias(int reg_max) {
  std::vector<float> b(static_cast<std::size_t>(4 * reg_max), -30.0f);
  for (int side = 0; side < 4; ++side) {
    b[static_cast<std::size_t>(side * reg_max)] = 0.0f;
    b[static_cast<std::size_t>(side * reg_max + 1)] = 0.0f;
  }
  return b;
}

/// The tiny YOLOv8-seg: input 32 x 32, classes {leaf, stalk}, 2 mask coefficients, reg_max 16, two levels
/// (stride 16: a 2 x 2 grid, stride 32: 1 x 1), prototypes at stride 4 (8 x 8). Every cell predicts a box of
/// exactly its own cell (all sides 0.5 cells). Level 0 says leaf (logit 2, score 0.881), level 1 stalk (logit 1,
/// score 0.731); level 0's coefficients (1, 0) select prototype 0 (logit +10 everywhere: a full mask), level 1's
/// (0, 1) prototype 1 (logit -10: an empty mask).
inline Model tiny_yolo() {
  Model m;
  Pb& g = m.graph;
  g.str(2, "tiny_yolov8_seg");
  g.msg(11, value_info("images", {1, 3, 32, 32}));
  const int reg = 16;
  const int64_t strides[2] = {16, 32};
  const std::vector<float> cls[2] = {{2.0f, -5.0f}, {-5.0f, 1.0f}};
  const std::vector<float> coeff[2] = {{1.0f, 0.0f}, {0.0f, 1.0f}};
  for (int l = 0; l < 2; ++l) {
    const std::string i = std::to_string(l);
    add_constant_conv(g, "/model.22/cv2." + i + "/cv2." + i + ".2/Conv", "box" + i, half_cell_box_bias(reg), strides[l], 32);
    add_constant_conv(g, "/model.22/cv3." + i + "/cv3." + i + ".2/Conv", "cls" + i, cls[l], strides[l], 32);
    add_constant_conv(g, "/model.22/cv4." + i + "/cv4." + i + ".2/Conv", "coeff" + i, coeff[l], strides[l], 32);
  }
  add_constant_conv(g, "/model.22/proto/cv3/conv/Conv", "protos", {10.0f, -10.0f}, 4, 32);
  m.metadata = {{"names", "{0: 'leaf', 1: 'stalk'}"}, {"imgsz", "[32, 32]"}, {"task", "segment"}};
  return m;
}

/// TensorProto initializer (int64, e.g. a Reshape's shape), as raw little-endian bytes.
inline Pb int64_initializer(const std::string& name, const std::vector<int64_t>& values) {
  Pb t;
  t.i64(1, static_cast<int64_t>(values.size()));
  t.i64(2, 7 /*INT64*/);
  t.str(8, name);
  std::string raw(values.size() * 8, '\0');
  if (!values.empty()) std::memcpy(&raw[0], values.data(), raw.size());
  t.str(9, raw);
  return t;
}

/// A tiny model with an exporter-style decoded head that OpenCV can run: output0 [1, 4 + 2 + 2, 1] (one anchor:
/// cx 16, cy 8, w 8, h 4 input px; class scores 0.1 and 0.9; coefficients 1, 0) and output1 [1, 2, 8, 8]
/// (prototype 0 = +10, prototype 1 = -10), over an input of 32 x 32; classes {leaf, stalk}.
inline Model tiny_decoded() {
  Model m;
  Pb& g = m.graph;
  g.str(2, "tiny_decoded");
  g.msg(11, value_info("images", {1, 3, 32, 32}));
  add_constant_conv(g, "/head/Conv", "head4d", {16.0f, 8.0f, 8.0f, 4.0f, 0.1f, 0.9f, 1.0f, 0.0f}, 32, 32,
                    false);
  g.msg(5, int64_initializer("shape3", {1, 8, 1}));
  g.msg(1, Pb().str(1, "head4d").str(1, "shape3").str(2, "output0").str(3, "/head/Reshape").str(4, "Reshape"));
  g.msg(12, value_info("output0", {1, 8, 1}));
  add_constant_conv(g, "/proto/Conv", "output1", {10.0f, -10.0f}, 4, 32);
  m.metadata = {{"names", "{0: 'leaf', 1: 'stalk'}"}, {"imgsz", "[32, 32]"}};
  return m;
}

/// A valid ONNX model without any YOLO head: y = Relu(images).
inline Model no_head() {
  Model m;
  Pb& g = m.graph;
  g.str(2, "no_head");
  g.msg(11, value_info("images", {1, 3, 32, 32}));
  g.msg(1, Pb().str(1, "images").str(2, "y").str(3, "/model.0/act/Relu").str(4, "Relu"));
  g.msg(12, value_info("y", {1, 3, 32, 32}));
  m.metadata = {{"names", "{0: 'leaf', 1: 'stalk'}"}};
  return m;
}

}  // namespace tiny_onnx
