#include "cornfusion/segmentation/yolo_decode.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace cornfusion::segmentation {
namespace {

/// Python's round(): to nearest, ties to even (what Ultralytics' letterbox arithmetic uses).
int py_round(double x) { return static_cast<int>(std::nearbyint(x)); }

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

std::string shape_of(const cv::Mat& m) {
  std::string s = "[";
  for (int d = 0; d < m.dims; ++d) s += (d ? "," : "") + std::to_string(m.size[d]);
  return s + "]";
}

void check_nchw(const cv::Mat& m, const std::string& what) {
  if (m.empty() || m.dims != 4 || m.size[0] != 1 || m.type() != CV_32F || !m.isContinuous()) {
    throw std::invalid_argument(what + " must be a continuous float [1, C, H, W] tensor, is " + shape_of(m));
  }
}

}  // namespace

Letterbox Letterbox::of(int width, int height, int input_size) {
  if (width <= 0 || height <= 0 || input_size <= 0) throw std::invalid_argument("Letterbox::of: sizes must be > 0");
  Letterbox lb;
  lb.input_size = input_size;
  lb.gain = std::min(static_cast<double>(input_size) / height, static_cast<double>(input_size) / width);
  lb.resized_width = std::clamp(py_round(width * lb.gain), 1, input_size);
  lb.resized_height = std::clamp(py_round(height * lb.gain), 1, input_size);
  lb.pad_x = py_round((input_size - lb.resized_width) / 2.0 - 0.1);
  lb.pad_y = py_round((input_size - lb.resized_height) / 2.0 - 0.1);
  return lb;
}

cv::Rect2f Letterbox::to_image(const cv::Rect2f& b) const {
  const double bx = b.x, by = b.y, bw = b.width, bh = b.height;
  const double x1 = (bx - pad_x) / gain, y1 = (by - pad_y) / gain;
  const double x2 = (bx + bw - pad_x) / gain, y2 = (by + bh - pad_y) / gain;
  return cv::Rect2f(static_cast<float>(x1), static_cast<float>(y1), static_cast<float>(x2 - x1),
                    static_cast<float>(y2 - y1));
}

cv::Mat letterbox_image(const cv::Mat& image, const Letterbox& lb) {
  if (image.empty() || image.type() != CV_8UC3) throw std::invalid_argument("letterbox_image: CV_8UC3 image expected");
  cv::Mat resized;
  if (image.cols == lb.resized_width && image.rows == lb.resized_height) {
    resized = image;
  } else {
    cv::resize(image, resized, cv::Size(lb.resized_width, lb.resized_height), 0.0, 0.0, cv::INTER_LINEAR);
  }
  cv::Mat out;
  cv::copyMakeBorder(resized, out, lb.pad_y, lb.input_size - lb.resized_height - lb.pad_y, lb.pad_x,
                     lb.input_size - lb.resized_width - lb.pad_x, cv::BORDER_CONSTANT, cv::Scalar::all(114));
  return out;
}

HeadLayout check_head(const HeadTensors& t) {
  if (t.box.empty() || t.box.size() != t.cls.size() || t.box.size() != t.coeff.size()) {
    throw std::invalid_argument("head: needs the same number (> 0) of box, class and coefficient tensors, has " +
                                std::to_string(t.box.size()) + " / " + std::to_string(t.cls.size()) + " / " +
                                std::to_string(t.coeff.size()));
  }
  if (t.input_size <= 0) throw std::invalid_argument("head: input_size must be > 0");
  HeadLayout h;
  h.levels = static_cast<int>(t.box.size());
  for (int l = 0; l < h.levels; ++l) {
    const std::string lv = " of level " + std::to_string(l);
    const auto k = static_cast<std::size_t>(l);
    check_nchw(t.box[k], "box tensor" + lv);
    check_nchw(t.cls[k], "class tensor" + lv);
    check_nchw(t.coeff[k], "coefficient tensor" + lv);
    const int H = t.box[k].size[2], W = t.box[k].size[3];
    if (t.cls[k].size[2] != H || t.cls[k].size[3] != W || t.coeff[k].size[2] != H || t.coeff[k].size[3] != W) {
      throw std::invalid_argument("head: grids" + lv + " differ: box " + shape_of(t.box[k]) + ", class " +
                                  shape_of(t.cls[k]) + ", coefficients " + shape_of(t.coeff[k]));
    }
    if (t.box[k].size[1] % 4 != 0) throw std::invalid_argument("head: box tensor" + lv + " has " +
                                                                std::to_string(t.box[k].size[1]) + " channels, not 4 x bins");
    const int reg = t.box[k].size[1] / 4, nc = t.cls[k].size[1], nm = t.coeff[k].size[1];
    if (l == 0) {
      h.reg_max = reg;
      h.num_classes = nc;
      h.num_coeffs = nm;
    } else if (reg != h.reg_max || nc != h.num_classes || nm != h.num_coeffs) {
      throw std::invalid_argument("head: channel counts" + lv + " differ from level 0");
    }
    if (W != H || t.input_size % W != 0) {
      throw std::invalid_argument("head: grid " + std::to_string(W) + "x" + std::to_string(H) + lv +
                                  " does not divide the input size " + std::to_string(t.input_size));
    }
    h.strides.push_back(t.input_size / W);
    h.anchors += H * W;
  }
  check_nchw(t.protos, "prototype tensor");
  if (t.protos.size[1] != h.num_coeffs) {
    throw std::invalid_argument("head: " + std::to_string(t.protos.size[1]) + " prototypes but " +
                                std::to_string(h.num_coeffs) + " mask coefficients");
  }
  return h;
}

std::vector<Candidate> decode_raw_head(const HeadTensors& t, float min_score) {
  const HeadLayout h = check_head(t);
  std::vector<Candidate> out;
  std::vector<float> bins(static_cast<std::size_t>(h.reg_max));
  int anchor0 = 0;
  for (int l = 0; l < h.levels; ++l) {
    const auto k = static_cast<std::size_t>(l);
    const int H = t.box[k].size[2], W = t.box[k].size[3], plane = H * W;
    const float stride = static_cast<float>(h.strides[k]);
    const float* box = t.box[k].ptr<float>();
    const float* cls = t.cls[k].ptr<float>();
    const float* coeff = t.coeff[k].ptr<float>();
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const int cell = y * W + x;
        int best = 0;
        float best_logit = cls[cell];
        for (int c = 1; c < h.num_classes; ++c) {
          const float v = cls[c * plane + cell];
          if (v > best_logit) {
            best_logit = v;
            best = c;
          }
        }
        const float score = sigmoid(best_logit);
        if (!(score > min_score)) continue;
        float dist[4];
        for (int side = 0; side < 4; ++side) {
          float mx = -INFINITY;
          for (int i = 0; i < h.reg_max; ++i) {
            bins[static_cast<std::size_t>(i)] = box[(side * h.reg_max + i) * plane + cell];
            mx = std::max(mx, bins[static_cast<std::size_t>(i)]);
          }
          float sum = 0.0f, expectation = 0.0f;
          for (int i = 0; i < h.reg_max; ++i) {
            const float e = std::exp(bins[static_cast<std::size_t>(i)] - mx);
            sum += e;
            expectation += e * static_cast<float>(i);
          }
          dist[side] = expectation / sum;
        }
        const float ax = static_cast<float>(x) + 0.5f, ay = static_cast<float>(y) + 0.5f;
        const float x1 = (ax - dist[0]) * stride, y1 = (ay - dist[1]) * stride;
        const float x2 = (ax + dist[2]) * stride, y2 = (ay + dist[3]) * stride;
        Candidate c;
        c.anchor = anchor0 + cell;
        c.box = cv::Rect2f(x1, y1, x2 - x1, y2 - y1);
        c.class_id = best;
        c.score = score;
        c.coeffs.resize(static_cast<std::size_t>(h.num_coeffs));
        for (int m = 0; m < h.num_coeffs; ++m) c.coeffs[static_cast<std::size_t>(m)] = coeff[m * plane + cell];
        out.push_back(std::move(c));
      }
    }
    anchor0 += plane;
  }
  return out;
}

std::vector<Candidate> decode_output0(const cv::Mat& output0, int num_coeffs, float min_score) {
  if (output0.empty() || output0.dims != 3 || output0.size[0] != 1 || output0.type() != CV_32F ||
      !output0.isContinuous()) {
    throw std::invalid_argument("output0 must be a continuous float [1, 4 + nc + nm, anchors] tensor, is " +
                                shape_of(output0));
  }
  const int rows = output0.size[1], n = output0.size[2];
  const int nc = rows - 4 - num_coeffs;
  if (num_coeffs < 0 || nc < 1) {
    throw std::invalid_argument("output0 has " + std::to_string(rows) + " rows: too few for 4 box + classes + " +
                                std::to_string(num_coeffs) + " coefficients");
  }
  const float* d = output0.ptr<float>();
  std::vector<Candidate> out;
  for (int a = 0; a < n; ++a) {
    int best = 0;
    float best_score = d[4 * n + a];
    for (int c = 1; c < nc; ++c) {
      const float v = d[(4 + c) * n + a];
      if (v > best_score) {
        best_score = v;
        best = c;
      }
    }
    if (!(best_score > min_score)) continue;
    const float cx = d[a], cy = d[n + a], w = d[2 * n + a], hh = d[3 * n + a];
    Candidate c;
    c.anchor = a;
    c.box = cv::Rect2f(cx - w / 2, cy - hh / 2, w, hh);
    c.class_id = best;
    c.score = best_score;
    c.coeffs.resize(static_cast<std::size_t>(num_coeffs));
    for (int m = 0; m < num_coeffs; ++m) c.coeffs[static_cast<std::size_t>(m)] = d[(4 + nc + m) * n + a];
    out.push_back(std::move(c));
  }
  return out;
}

float iou(const cv::Rect2f& a, const cv::Rect2f& b) {
  const float ix = std::max(0.0f, std::min(a.x + a.width, b.x + b.width) - std::max(a.x, b.x));
  const float iy = std::max(0.0f, std::min(a.y + a.height, b.y + b.height) - std::max(a.y, b.y));
  const float inter = ix * iy;
  const float uni = std::max(0.0f, a.width) * std::max(0.0f, a.height) +
                    std::max(0.0f, b.width) * std::max(0.0f, b.height) - inter;
  return uni > 0.0f ? inter / uni : 0.0f;
}

std::vector<Candidate> nms_per_class(std::vector<Candidate> candidates, float iou_threshold, int max_detections) {
  std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    return a.score != b.score ? a.score > b.score : a.anchor < b.anchor;
  });
  std::vector<Candidate> kept;
  for (auto& c : candidates) {
    if (static_cast<int>(kept.size()) >= max_detections) break;
    bool keep = true;
    for (const auto& k : kept) {
      if (k.class_id == c.class_id && iou(k.box, c.box) > iou_threshold) {
        keep = false;
        break;
      }
    }
    if (keep) kept.push_back(std::move(c));
  }
  return kept;
}

Detection to_detection(const Candidate& c, const cv::Mat& protos, const Letterbox& lb, int width, int height,
                       float mask_threshold, bool with_mask) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("to_detection: image size must be > 0");
  Detection d;
  d.class_id = c.class_id;
  d.score = c.score;
  d.anchor = c.anchor;
  const cv::Rect2f b = lb.to_image(c.box);
  const float W = static_cast<float>(width), H = static_cast<float>(height);
  const float x1 = std::clamp(b.x, 0.0f, W), y1 = std::clamp(b.y, 0.0f, H);
  const float x2 = std::clamp(b.x + b.width, 0.0f, W), y2 = std::clamp(b.y + b.height, 0.0f, H);
  d.box = cv::Rect2f(x1, y1, x2 - x1, y2 - y1);
  int px0 = std::min(static_cast<int>(std::floor(x1)), width - 1);
  int py0 = std::min(static_cast<int>(std::floor(y1)), height - 1);
  int px1 = std::clamp(static_cast<int>(std::ceil(x2)), px0 + 1, width);
  int py1 = std::clamp(static_cast<int>(std::ceil(y2)), py0 + 1, height);
  d.box_px = cv::Rect(px0, py0, px1 - px0, py1 - py0);
  if (!with_mask) return d;

  if (protos.dims != 4 || protos.type() != CV_32F || protos.size[1] != static_cast<int>(c.coeffs.size())) {
    throw std::invalid_argument("to_detection: prototypes " + shape_of(protos) + " do not match " +
                                std::to_string(c.coeffs.size()) + " coefficients");
  }
  const int nm = protos.size[1], hp = protos.size[2], wp = protos.size[3];
  // m = sigmoid(coeffs . protos) at prototype resolution.
  const cv::Mat P(nm, hp * wp, CV_32F, const_cast<float*>(protos.ptr<float>()));
  const cv::Mat coeffs(1, nm, CV_32F, const_cast<float*>(c.coeffs.data()));
  cv::Mat logits = coeffs * P;
  cv::Mat m;
  cv::exp(-logits, m);
  m = 1.0 / (1.0 + m);
  m = m.reshape(1, hp);
  // Sample it at the centres of box_px's pixels: image u -> input (u + 0.5) * gain + pad -> prototype
  // (input / ratio) - 0.5 (pixel-centre convention of a bilinear resize).
  const double rx = static_cast<double>(lb.input_size) / wp, ry = static_cast<double>(lb.input_size) / hp;
  const double ax = lb.gain / rx, ay = lb.gain / ry;
  const double bx = ((d.box_px.x + 0.5) * lb.gain + lb.pad_x) / rx - 0.5;
  const double by = ((d.box_px.y + 0.5) * lb.gain + lb.pad_y) / ry - 0.5;
  const cv::Matx23d M(ax, 0.0, bx, 0.0, ay, by);
  cv::Mat sampled;
  cv::warpAffine(m, sampled, M, d.box_px.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
  cv::compare(sampled, static_cast<double>(mask_threshold), d.mask, cv::CMP_GT);
  // Crop to the (continuous) box: pixels of box_px whose centre lies outside it are cleared.
  for (int i = 0; i < d.box_px.width; ++i) {
    const float u = static_cast<float>(d.box_px.x + i) + 0.5f;
    if (u < x1 || u > x2) d.mask.col(i).setTo(0);
  }
  for (int j = 0; j < d.box_px.height; ++j) {
    const float v = static_cast<float>(d.box_px.y + j) + 0.5f;
    if (v < y1 || v > y2) d.mask.row(j).setTo(0);
  }
  return d;
}

}  // namespace cornfusion::segmentation
