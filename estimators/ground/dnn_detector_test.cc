// dnn_detector on a network the test writes (test/kit/onnx_writer.h, dark_blob_onnx): a
// "detector" of the darkest blob built from standard ONNX operators (the centroid of the pixels
// below a level, as one YOLOv5-layout row), so the decoding, the scaling back to the frame and the refusals
// are checked through OpenCV's DNN module without shipping a trained model.
#include "skyfix/estimators/ground/dnn_detector.h"

#include <gtest/gtest.h>

#include <fstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/test/kit/onnx_writer.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

constexpr int kW = 128, kH = 96;

std::string dark_blob_network(float level, float box_px, const std::vector<std::int64_t>& shape = {1, 1, 6}) {
  return testing::dark_blob_onnx(kW, kH, level, box_px, shape);
}

TEST(DnnDetector, RunsAnOnnxNetworkAndScalesItsYolov5BoxBackToTheFrame) {
  testing::TempDir dir("dnn");
  std::ofstream(dir / "blob.onnx", std::ios::binary) << dark_blob_network(0.5f, 8);
  // A 640 x 480 bright frame with a dark 40 x 40 square centred at (300, 140).
  cv::Mat frame(480, 640, CV_8UC3, cv::Scalar(220, 220, 220));
  frame(cv::Rect(280, 120, 40, 40)).setTo(cv::Scalar(20, 20, 20));
  DnnDetectorOptions o;
  o.model = dir / "blob.onnx";
  o.input_width = kW, o.input_height = kH;
  DnnDetector d(o);
  const auto found = d.detect(frame);
  ASSERT_EQ(found.size(), 1u);
  // The network sees the frame at a fifth of its size: the centroid comes back within a
  // pixel of the frame's, the 8 px box as 40 x 40.
  EXPECT_NEAR(found[0].centre.x, 299.5, 1.0);
  EXPECT_NEAR(found[0].centre.y, 139.5, 1.0);
  EXPECT_NEAR(found[0].box.width, 40, 1e-6);
  EXPECT_NEAR(found[0].box.height, 40, 1e-6);
  EXPECT_NEAR(found[0].score, 0.9, 1e-6);

  // Below the score threshold nothing is found; a class filter that does not match, neither.
  o.score_threshold = 0.95;
  EXPECT_TRUE(DnnDetector(o).detect(frame).empty());
  o.score_threshold = 0.25, o.class_id = 3;
  EXPECT_TRUE(DnnDetector(o).detect(frame).empty());
  // The [1, 1, 6] rows read as yolov8 ([1, 4 + C, N]) are one value per box: refused by shape.
  o.class_id = -1, o.layout = "yolov8";
  EXPECT_THROW(DnnDetector(o).detect(frame), Error);
  std::ofstream(dir / "blob8.onnx", std::ios::binary) << dark_blob_network(0.5f, 8, {1, 6, 1});
  o.model = dir / "blob8.onnx";
  const auto v8 = DnnDetector(o).detect(frame);
  ASSERT_EQ(v8.size(), 1u);
  EXPECT_NEAR(v8[0].centre.x, 299.5, 1.0);
  EXPECT_EQ(v8[0].class_id, 1);
  EXPECT_NEAR(v8[0].score, 1.0, 1e-6);
}

TEST(DnnDetector, NamesAFileThatIsMissingOrNotANetwork) {
  testing::TempDir dir("dnn_bad");
  DnnDetectorOptions o;
  o.model = dir / "none.onnx";
  try {
    DnnDetector d(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("none.onnx: no such model file"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "junk.onnx") << "not a network";
  o.model = dir / "junk.onnx";
  try {
    DnnDetector d(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("junk.onnx: not an ONNX network OpenCV can run"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace skyfix
