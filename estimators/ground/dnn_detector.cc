#include "skyfix/estimators/ground/dnn_detector.h"

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

struct DnnDetector::Impl {
  cv::dnn::Net net;
};

DnnDetector::DnnDetector(const DnnDetectorOptions& o) : o_(o), impl_(std::make_unique<Impl>()) {
  if (o.layout != "yolov5" && o.layout != "yolov8")
    throw Error("dnn detector: layout '" + o.layout + "': yolov5 or yolov8");
  if (!std::filesystem::exists(o.model)) throw Error(o.model.string() + ": no such model file");
  try {
    impl_->net = cv::dnn::readNetFromONNX(o.model.string());
  } catch (const cv::Exception& e) {
    throw Error(o.model.string() + ": not an ONNX network OpenCV can run: " + e.err);
  }
  if (impl_->net.empty()) throw Error(o.model.string() + ": an empty network");
  impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
}

DnnDetector::~DnnDetector() = default;
DnnDetector::DnnDetector(DnnDetector&&) noexcept = default;

std::vector<DnnDetection> DnnDetector::detect(const cv::Mat& image) {
  if (image.empty()) throw Error("dnn detector: empty image");
  cv::Mat bgr = image;
  if (image.channels() == 1) cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  if (image.channels() == 4) cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  const cv::Mat blob = cv::dnn::blobFromImage(bgr, o_.scale, cv::Size(o_.input_width, o_.input_height), cv::Scalar(),
                                              o_.swap_rb, false, CV_32F);
  impl_->net.setInput(blob);
  cv::Mat out;
  try {
    out = impl_->net.forward();
  } catch (const cv::Exception& e) {
    throw Error(o_.model.string() + ": inference failed: " + e.err);
  }
  // [1, N, K] (yolov5) or [1, K, N] (yolov8), as N x K rows.
  if (out.dims < 2) throw Error(o_.model.string() + ": an output of " + std::to_string(out.dims) + " dimensions");
  const int a = out.size[out.dims - 2], b = out.size[out.dims - 1];
  cv::Mat rows(a, b, CV_32F, out.ptr<float>());
  if (o_.layout == "yolov8") rows = rows.t();
  const int k = rows.cols, first_class = o_.layout == "yolov5" ? 5 : 4;
  if (k <= first_class)
    throw Error(o_.model.string() + ": output rows of " + std::to_string(k) + " values; " + o_.layout + " needs " +
                std::to_string(first_class + 1) + " or more (a box, " + (o_.layout == "yolov5" ? "objectness, " : "") +
                "class scores)");
  const double sx = double(image.cols) / o_.input_width, sy = double(image.rows) / o_.input_height;
  std::vector<cv::Rect2d> boxes;
  std::vector<float> scores;
  std::vector<int> classes;
  for (int r = 0; r < rows.rows; ++r) {
    const float* v = rows.ptr<float>(r);
    const float* cls = v + first_class;
    const int best = static_cast<int>(std::max_element(cls, v + k) - cls);
    const double score = (o_.layout == "yolov5" ? v[4] : 1.0f) * cls[best];
    if (score < o_.score_threshold || (o_.class_id >= 0 && best != o_.class_id)) continue;
    if (!std::isfinite(score) || !std::all_of(v, v + 4, [](float x) { return std::isfinite(x); })) {
      ++non_finite_;
      continue;
    }
    boxes.emplace_back((v[0] - v[2] / 2) * sx, (v[1] - v[3] / 2) * sy, v[2] * sx, v[3] * sy);
    scores.push_back(static_cast<float>(score));
    classes.push_back(best);
  }
  std::vector<int> keep;
  cv::dnn::NMSBoxes(boxes, scores, static_cast<float>(o_.score_threshold), static_cast<float>(o_.nms_threshold), keep);
  std::vector<DnnDetection> found;
  for (int i : keep) {
    DnnDetection d;
    d.box = boxes[i];
    // The network's coordinates are continuous (a pixel spans [u, u + 1)); skyfix pixels have
    // (0, 0) at the centre of the top-left pixel.
    d.centre = cv::Point2d(boxes[i].x + boxes[i].width / 2 - 0.5, boxes[i].y + boxes[i].height / 2 - 0.5);
    d.score = scores[i];
    d.class_id = classes[i];
    found.push_back(d);
  }
  std::sort(found.begin(), found.end(), [](const auto& x, const auto& y) { return x.score > y.score; });
  return found;
}

}  // namespace skyfix
