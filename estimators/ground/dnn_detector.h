// A drone found by a neural network: OpenCV's DNN module running a user-supplied ONNX model
// (a YOLO detector trained on drones, as the ground stereo tracker paper used), its output decoded to boxes.
//
//   DnnDetectorOptions o;
//   o.model = "drone_yolov5s.onnx";
//   DnnDetector d(o);
//   std::vector<DnnDetection> found = d.detect(image);   // best first, after NMS
//
// The frame is resized to input_width x input_height (stretched; boxes are scaled back),
// scaled by `scale` (1/255: pixels in [0, 1]), colour order swapped when `swap_rb` (OpenCV's
// BGR to the RGB most models are trained on); a gray frame is made three-channel first. The
// output is one tensor in one of two layouts:
//   yolov5  [1, N, 5 + C]: cx, cy, w, h (input pixels), objectness, C class scores;
//           score = objectness x the best class score (YOLOv5, v7);
//   yolov8  [1, 4 + C, N]: cx, cy, w, h, C class scores; score = the best class score
//           (YOLOv8, v11, exported with `yolo export format=onnx`).
// Box coordinates are continuous (a pixel spans [u, u + 1), as YOLO's); the centre is returned
// in skyfix's pixel convention ((0, 0) the centre of the top-left pixel). Boxes under score_threshold, or of another
// class than class_id (>= 0), are dropped; the rest go through non-maximum suppression (nms_threshold, IoU). Rows with
// a non-finite box or score are dropped and counted. Inference runs on the CPU.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "skyfix/core/params/params.h"

namespace skyfix {

struct DnnDetectorOptions {
  std::filesystem::path model;
  int input_width = 640, input_height = 640;
  double scale = 1.0 / 255;
  bool swap_rb = true;
  std::string layout = "yolov5";  // "yolov5" | "yolov8"
  double score_threshold = 0.25;
  double nms_threshold = 0.45;
  int class_id = -1;  // -1: any class
  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<DnnDetectorOptions>& s) { declare_fields(s); }
};

struct DnnDetection {
  cv::Rect2d box;  // in the frame's pixels
  cv::Point2d centre;
  double score = 0;
  int class_id = 0;
};

class DnnDetector {
 public:
  // Throws Error naming the file when it cannot be read as a network.
  explicit DnnDetector(const DnnDetectorOptions& o);
  ~DnnDetector();
  DnnDetector(DnnDetector&&) noexcept;
  // Throws Error for an empty frame or an output of neither layout's shape.
  std::vector<DnnDetection> detect(const cv::Mat& image);
  // Output rows with a NaN or infinite box or score, dropped (a model's 0/0).
  long non_finite() const { return non_finite_; }

 private:
  struct Impl;  // the cv::dnn::Net
  DnnDetectorOptions o_;
  std::unique_ptr<Impl> impl_;
  long non_finite_ = 0;
};

template <class O>
void DnnDetectorOptions::declare_fields(Schema<O>& s) {
  using T = DnnDetectorOptions;
  s.template param<std::filesystem::path>("model", &T::model)
      .required()
      .doc("ONNX file of a detector (a YOLO trained on drones: `yolo export format=onnx`), run by OpenCV DNN");
  s.template param<int>("input_width", &T::input_width)
      .range(8, 8192)
      .unit("px")
      .doc("the network's input width: frames are resized to it (stretched), boxes scaled back");
  s.template param<int>("input_height", &T::input_height).range(8, 8192).unit("px").doc("its input height");
  s.template param<double>("scale", &T::scale).range(1e-6, 10).doc("pixel scale (1/255: pixels in [0, 1])");
  s.template param<bool>("swap_rb", &T::swap_rb).doc("BGR to RGB before the network (most models want RGB)");
  s.template param<std::string>("layout", &T::layout)
      .choices({"yolov5", "yolov8"})
      .doc("output layout: yolov5 [1, N, 5 + C] with objectness (v5, v7); yolov8 [1, 4 + C, N] (v8, v11)");
  s.template param<double>("score_threshold", &T::score_threshold)
      .range(0, 1)
      .doc("boxes scoring less are dropped (yolov5: objectness x class score)");
  s.template param<double>("nms_threshold", &T::nms_threshold)
      .range(0, 1)
      .doc("non-maximum suppression: boxes overlapping a better one by more IoU are dropped");
  s.template param<int>("class_id", &T::class_id).range(-1, 100000).doc("the drone's class in the model; -1: any class");
}

}  // namespace skyfix
