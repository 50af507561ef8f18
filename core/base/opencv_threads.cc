// SKYFIX_OPENCV_THREADS=N sets OpenCV's worker thread count for the whole process (0: run
// OpenCV's parallel loops sequentially), before anything runs: it is read when this library
// loads. `make test-asan` sets it to 0: LeakSanitizer's exit-time scan can crash ("Tracer
// caught signal 11") while OpenCV's TBB workers are still alive, so sanitized runs keep
// OpenCV single-threaded. skyfix's own threads (executors, tile building) are unaffected.
#include <opencv2/core/utility.hpp>

#include <cstdlib>
#include <string>

namespace {

const bool kApplied = [] {
  const char* v = std::getenv("SKYFIX_OPENCV_THREADS");
  if (!v || !*v) return false;
  try {
    cv::setNumThreads(std::stoi(v));
  } catch (...) {
    return false;  // not a number: leave OpenCV's default
  }
  return true;
}();

}  // namespace
