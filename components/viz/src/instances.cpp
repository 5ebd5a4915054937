#include "cornfusion/viz/instances.hpp"

#include <cstdint>

#include "util.hpp"

namespace cornfusion::viz {
namespace {

/// round(2^32 / g^k), k = 1, 2, 3, g = 1.2207440846... (the real root of x^4 = x + 1): the R3
/// low-discrepancy sequence (Roberts 2018) as a multiplicative hash, n -> frac(n / g^k), so that
/// consecutive ids spread evenly over the colour box instead of clumping as random colours do.
constexpr uint32_t kR3Multiplier[3] = {3518319155u, 2882110345u, 2360945575u};

struct Family {
  double hue_lo_deg, hue_hi_deg, sat_lo, sat_hi, val_lo, val_hi;
};

constexpr Family kSoil{15.0, 45.0, 0.40, 0.90, 0.20, 0.42};
constexpr Family kLeaf{50.0, 150.0, 0.45, 1.0, 0.55, 1.0};
constexpr Family kStalk{-20.0, 35.0, 0.55, 1.0, 0.55, 1.0};
constexpr Family kAny{0.0, 360.0, 0.45, 1.0, 0.60, 1.0};

const Family& family_of(int object_class) {
  switch (object_class) {
    case 0: return kSoil;
    case 1: return kLeaf;
    case 2: return kStalk;
    default: return kAny;
  }
}

double unit(uint32_t id, int k) {
  const uint32_t h = id * kR3Multiplier[k];  // mod 2^32
  return static_cast<double>(h) / 4294967296.0;
}

}  // namespace

cv::Vec3b instance_color_bgr(int32_t instance_id, int object_class) {
  if (instance_id == 0) return cv::Vec3b(0, 0, 0);
  const auto id = static_cast<uint32_t>(instance_id);
  const Family& f = family_of(object_class);
  const double hue = f.hue_lo_deg + unit(id, 0) * (f.hue_hi_deg - f.hue_lo_deg);
  const double sat = f.sat_lo + unit(id, 1) * (f.sat_hi - f.sat_lo);
  const double val = f.val_lo + unit(id, 2) * (f.val_hi - f.val_lo);
  return detail::hsv_to_bgr(hue, sat, val);
}

cv::Mat instance_boundaries(const cv::Mat& instance_ids) {
  detail::require_type("instance_boundaries", "instance_ids", instance_ids, CV_32SC1);
  cv::Mat mask(instance_ids.size(), CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < instance_ids.rows; ++r) {
    const int32_t* row = instance_ids.ptr<int32_t>(r);
    const int32_t* below = r + 1 < instance_ids.rows ? instance_ids.ptr<int32_t>(r + 1) : nullptr;
    uint8_t* dst = mask.ptr<uint8_t>(r);
    for (int c = 0; c < instance_ids.cols; ++c) {
      const bool right_differs = c + 1 < instance_ids.cols && row[c + 1] != row[c];
      const bool below_differs = below != nullptr && below[c] != row[c];
      if (right_differs || below_differs) dst[c] = 255;
    }
  }
  return mask;
}

cv::Mat instance_to_color(const cv::Mat& instance_ids, const cv::Mat& object_class,
                          const InstanceColorOptions& options) {
  constexpr const char* kFn = "instance_to_color";
  detail::require_type(kFn, "instance_ids", instance_ids, CV_32SC1);
  if (!object_class.empty()) {
    detail::require_type(kFn, "object_class", object_class, CV_8UC1);
    detail::require_size(kFn, "object_class", object_class, instance_ids.size());
  }
  if (instance_ids.empty()) return cv::Mat();
  cv::Mat out(instance_ids.size(), CV_8UC3);
  // Neighbouring pixels mostly share an instance: remember the last lookup.
  int32_t last_id = 0;
  int last_class = kUnknownClass;
  cv::Vec3b last_color(0, 0, 0);
  for (int r = 0; r < instance_ids.rows; ++r) {
    const int32_t* ids = instance_ids.ptr<int32_t>(r);
    const uint8_t* classes = object_class.empty() ? nullptr : object_class.ptr<uint8_t>(r);
    cv::Vec3b* dst = out.ptr<cv::Vec3b>(r);
    for (int c = 0; c < instance_ids.cols; ++c) {
      const int cls = classes != nullptr ? classes[c] : kUnknownClass;
      if (ids[c] != last_id || cls != last_class) {
        last_id = ids[c];
        last_class = cls;
        last_color = instance_color_bgr(last_id, last_class);
      }
      dst[c] = last_color;
    }
  }
  if (options.boundaries) out.setTo(options.boundary_bgr, instance_boundaries(instance_ids));
  return out;
}

}  // namespace cornfusion::viz
