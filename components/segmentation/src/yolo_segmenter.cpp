#include "cornfusion/segmentation/yolo_segmenter.hpp"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <regex>
#include <stdexcept>

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "cornfusion/segmentation/contours.hpp"
#include "cornfusion/segmentation/errors.hpp"
#include "cornfusion/segmentation/onnx_metadata.hpp"

namespace cornfusion::segmentation {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

SegmentationError layout_error(const std::string& path, const std::string& why) {
  return SegmentationError(SegmentationErrorCode::kModelLayout,
                           "model_path '" + path + "' is no usable YOLOv8-seg model: " + why);
}

/// The raw head's layers: per level the last convolution of cv2 (box), cv3 (class), cv4 (coefficients) of
/// the head module /model.N/, and the last layer of its /proto branch. Empty levels if not found.
struct RawHeadNames {
  std::vector<std::string> box, cls, coeff;
  std::string protos;
  bool found() const { return !box.empty() && !protos.empty(); }
};

RawHeadNames find_raw_head(const std::vector<std::string>& layers) {
  // e.g. "onnx_node!/model.22/cv2.0/cv2.0.2/Conv" (OpenCV 4.6 prefixes ONNX node names with "onnx_node!").
  static const std::regex head(R"(/model\.(\d+)/cv([234])\.(\d+)/cv\2\.\3\.2/Conv$)");
  static const std::regex proto(R"(/model\.(\d+)/proto/)");
  std::map<std::string, std::map<int, std::map<int, std::string>>> by_module;  // module -> branch -> level
  std::map<std::string, std::string> last_proto;                                // module -> last proto layer
  for (const auto& name : layers) {
    std::smatch m;
    if (std::regex_search(name, m, head)) {
      by_module[m[1].str()][std::stoi(m[2].str())][std::stoi(m[3].str())] = name;
    } else if (std::regex_search(name, m, proto)) {
      last_proto[m[1].str()] = name;  // layers come in topological order: the last one is the output
    }
  }
  RawHeadNames out;
  for (const auto& [module, branches] : by_module) {
    if (branches.size() != 3 || !last_proto.count(module)) continue;
    const auto& b2 = branches.at(2);
    const auto& b3 = branches.at(3);
    const auto& b4 = branches.at(4);
    if (b2.size() != b3.size() || b2.size() != b4.size()) continue;
    bool complete = true;
    for (int l = 0; l < static_cast<int>(b2.size()); ++l) complete = complete && b2.count(l) && b3.count(l) && b4.count(l);
    if (!complete) continue;
    for (int l = 0; l < static_cast<int>(b2.size()); ++l) {
      out.box.push_back(b2.at(l));
      out.cls.push_back(b3.at(l));
      out.coeff.push_back(b4.at(l));
    }
    out.protos = last_proto.at(module);
    break;
  }
  return out;
}

void check_image(const cv::Mat& image) {
  if (image.empty()) throw SegmentationError(SegmentationErrorCode::kEmptyImage, "yolov8_onnx: empty image");
  if (image.type() != CV_8UC3) {
    throw SegmentationError(SegmentationErrorCode::kWrongImageType,
                            "yolov8_onnx: a CV_8UC3 colour image is expected, got type " + std::to_string(image.type()));
  }
}

}  // namespace

struct YoloSegmenter::Impl {
  YoloOptions options;
  cv::dnn::Net net;
  std::vector<std::string> names;
  int input_size = 0;
  bool raw = false;
  RawHeadNames raw_names;
  std::vector<std::string> out_names;
  HeadLayout layout;
  int num_coeffs = 0;

  cv::Mat blob_of(const cv::Mat& image, bool bgr, Letterbox& lb) const {
    check_image(image);
    lb = Letterbox::of(image.cols, image.rows, input_size);
    cv::Mat boxed = letterbox_image(image, lb);
    return cv::dnn::blobFromImage(boxed, 1.0 / 255.0, cv::Size(), cv::Scalar(), /*swapRB=*/bgr, /*crop=*/false, CV_32F);
  }

  std::vector<cv::Mat> run(const cv::Mat& blob, const std::vector<std::string>& names_out) {
    net.setInput(blob);
    std::vector<cv::Mat> outs;
    net.forward(outs, names_out);
    return outs;
  }

  HeadTensors to_head(std::vector<cv::Mat>& outs) const {
    HeadTensors t;
    const std::size_t L = raw_names.box.size();
    for (std::size_t l = 0; l < L; ++l) {
      t.box.push_back(outs[3 * l]);
      t.cls.push_back(outs[3 * l + 1]);
      t.coeff.push_back(outs[3 * l + 2]);
    }
    t.protos = outs[3 * L];
    t.input_size = input_size;
    return t;
  }
};

YoloSegmenter::YoloSegmenter(const YoloOptions& o) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.options = o;
  const std::string& path = o.model_path;
  if (path.empty()) throw SegmentationError(SegmentationErrorCode::kModelFile, "model_path is empty");
  if (!std::ifstream(path, std::ios::binary)) {
    throw SegmentationError(SegmentationErrorCode::kModelFile, "model_path '" + path + "' cannot be read");
  }
  std::map<std::string, std::string> meta;
  try {
    meta = read_onnx_metadata(path);
  } catch (const std::invalid_argument& e) {
    throw SegmentationError(SegmentationErrorCode::kModelFile, std::string("model_path: ") + e.what());
  }
  try {
    d.net = cv::dnn::readNetFromONNX(path);
  } catch (const cv::Exception& e) {
    throw SegmentationError(SegmentationErrorCode::kModelFile,
                            "model_path '" + path + "': OpenCV DNN cannot load it: " + e.what());
  }
  if (d.net.empty()) throw SegmentationError(SegmentationErrorCode::kModelFile, "model_path '" + path + "': empty network");
  try {
    d.names = meta.count("names") ? parse_class_names(meta.at("names")) : std::vector<std::string>{};
  } catch (const std::invalid_argument& e) {
    throw layout_error(path, std::string("metadata 'names': ") + e.what());
  }
  if (d.names.empty()) d.names = o.class_names;
  d.input_size = o.imgsz > 0 ? o.imgsz : (meta.count("imgsz") ? parse_imgsz(meta.at("imgsz")) : 0);
  if (d.input_size <= 0) d.input_size = 640;
  if (o.head != "auto" && o.head != "raw" && o.head != "decoded") {
    throw std::invalid_argument("head must be auto, raw or decoded, is '" + o.head + "'");
  }

  d.raw_names = find_raw_head(d.net.getLayerNames());
  d.raw = o.head == "raw" || (o.head == "auto" && d.raw_names.found());
  if (d.raw && !d.raw_names.found()) {
    throw layout_error(path, "no raw YOLOv8 head layers (/model.N/cv2.i/cv2.i.2/Conv, cv3, cv4, /model.N/proto/)");
  }
  if (d.raw) {
    for (std::size_t l = 0; l < d.raw_names.box.size(); ++l) {
      d.out_names.push_back(d.raw_names.box[l]);
      d.out_names.push_back(d.raw_names.cls[l]);
      d.out_names.push_back(d.raw_names.coeff[l]);
    }
    d.out_names.push_back(d.raw_names.protos);
  } else {
    d.out_names = d.net.getUnconnectedOutLayersNames();
    if (d.out_names.size() != 2) {  // extra graph outputs: take the exporter's names if present
      const std::vector<std::string> layers = d.net.getLayerNames();
      const auto has = [&layers](const char* n) { return std::find(layers.begin(), layers.end(), n) != layers.end(); };
      if (has("output0") && has("output1")) d.out_names = {"output0", "output1"};
    }
    if (d.out_names.size() != 2) {
      throw layout_error(path, "decoded head: expected 2 outputs (output0, output1), has " + std::to_string(d.out_names.size()));
    }
  }

  // One forward pass on a grey input checks that the network runs and what it outputs.
  const cv::Mat grey(d.input_size, d.input_size, CV_8UC3, cv::Scalar::all(114));
  Letterbox lb;
  std::vector<cv::Mat> outs;
  try {
    outs = d.run(d.blob_of(grey, false, lb), d.out_names);
  } catch (const cv::Exception& e) {
    throw layout_error(path, std::string("OpenCV DNN forward failed") +
                                 (d.raw ? "" : " (OpenCV 4.6 cannot run the stock decoded head: use head raw or auto)") +
                                 ": " + e.what());
  }
  int nc = 0;
  if (d.raw) {
    try {
      d.layout = check_head(d.to_head(outs));
    } catch (const std::invalid_argument& e) {
      throw layout_error(path, e.what());
    }
    nc = d.layout.num_classes;
    d.num_coeffs = d.layout.num_coeffs;
  } else {
    // output0 [1, 4 + nc + nm, N], output1 [1, nm, Hp, Wp]; which is which by rank.
    if (outs[0].dims == 4) {
      std::swap(outs[0], outs[1]);
      std::swap(d.out_names[0], d.out_names[1]);
    }
    if (outs[0].dims != 3 || outs[1].dims != 4) throw layout_error(path, "decoded head: expected a 3-D output0 and a 4-D output1");
    d.num_coeffs = outs[1].size[1];
    nc = outs[0].size[1] - 4 - d.num_coeffs;
    if (nc < 1) throw layout_error(path, "decoded head: output0 has too few rows");
  }
  if (d.names.empty()) {
    throw layout_error(path, "no class names in the model's metadata and none in the class map ('names')");
  }
  if (static_cast<int>(d.names.size()) != nc) {
    throw layout_error(path, "the head has " + std::to_string(nc) + " classes, the names list " +
                                 std::to_string(d.names.size()));
  }
}

YoloSegmenter::~YoloSegmenter() = default;
YoloSegmenter::YoloSegmenter(YoloSegmenter&&) noexcept = default;
YoloSegmenter& YoloSegmenter::operator=(YoloSegmenter&&) noexcept = default;

YoloOutput YoloSegmenter::detect(const cv::Mat& image, bool bgr) {
  Impl& d = *impl_;
  YoloOutput out;
  auto t0 = Clock::now();
  Letterbox lb;
  const cv::Mat blob = d.blob_of(image, bgr, lb);
  out.timings.preprocess_ms = ms_since(t0);
  t0 = Clock::now();
  std::vector<cv::Mat> outs = d.run(blob, d.out_names);
  out.timings.forward_ms = ms_since(t0);
  t0 = Clock::now();
  std::vector<Candidate> candidates;
  cv::Mat protos;
  if (d.raw) {
    const HeadTensors t = d.to_head(outs);
    candidates = decode_raw_head(t, d.options.confidence_threshold);
    protos = t.protos;
  } else {
    candidates = decode_output0(outs[0], d.num_coeffs, d.options.confidence_threshold);
    protos = outs[1];
  }
  const std::vector<Candidate> kept = nms_per_class(std::move(candidates), d.options.nms_iou_threshold,
                                                    d.options.max_detections);
  out.detections.reserve(kept.size());
  for (const Candidate& c : kept) {
    out.detections.push_back(to_detection(c, protos, lb, image.cols, image.rows, d.options.mask_threshold, d.options.masks));
  }
  out.timings.decode_ms = ms_since(t0);
  return out;
}

HeadTensors YoloSegmenter::forward_raw(const cv::Mat& image, Letterbox* letterbox, bool bgr) {
  Impl& d = *impl_;
  if (!d.raw) throw layout_error(d.options.model_path, "forward_raw needs the raw head");
  Letterbox lb;
  std::vector<cv::Mat> outs = d.run(d.blob_of(image, bgr, lb), d.out_names);
  if (letterbox) *letterbox = lb;
  return d.to_head(outs);
}

std::vector<cv::Mat> YoloSegmenter::forward_layers(const cv::Mat& image, const std::vector<std::string>& layer_names,
                                                   bool bgr) {
  Letterbox lb;
  return impl_->run(impl_->blob_of(image, bgr, lb), layer_names);
}

const std::vector<std::string>& YoloSegmenter::class_names() const noexcept { return impl_->names; }
int YoloSegmenter::input_size() const noexcept { return impl_->input_size; }
bool YoloSegmenter::raw_head() const noexcept { return impl_->raw; }
const HeadLayout& YoloSegmenter::layout() const noexcept { return impl_->layout; }
const std::vector<std::string>& YoloSegmenter::head_layer_names() const noexcept { return impl_->out_names; }

common::InstanceSet to_instance_set(const std::vector<Detection>& detections,
                                    const std::vector<common::ObjectClass>& object_class_of, int width, int height,
                                    bool keep_masks, std::size_t* dropped_empty) {
  common::InstanceSet set;
  set.image_width = width;
  set.image_height = height;
  set.source = "yolov8_onnx";
  std::size_t empty = 0;
  for (const Detection& det : detections) {
    if (det.class_id < 0 || static_cast<std::size_t>(det.class_id) >= object_class_of.size()) continue;
    const common::ObjectClass cls = object_class_of[static_cast<std::size_t>(det.class_id)];
    if (cls == common::ObjectClass::kUnknown) continue;
    common::Instance in;
    in.object_class = cls;
    in.score = det.score;
    in.box = det.box_px;
    if (!det.mask.empty()) {
      in.contours = outer_contours(det.mask, det.box_px.tl());
      if (in.contours.empty()) {
        ++empty;
        continue;
      }
      if (keep_masks) in.mask = det.mask;
    } else {
      const cv::Rect& b = det.box_px;
      const auto x0 = static_cast<float>(b.x), y0 = static_cast<float>(b.y);
      const auto x1 = static_cast<float>(b.x + b.width - 1), y1 = static_cast<float>(b.y + b.height - 1);
      in.contours.push_back({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
    }
    in.id = static_cast<uint32_t>(set.instances.size() + 1);
    set.instances.push_back(std::move(in));
  }
  if (dropped_empty) *dropped_empty = empty;
  return set;
}

}  // namespace cornfusion::segmentation
