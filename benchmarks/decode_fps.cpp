// turbojav_decode_fps VIDEO: decode every frame with cv::VideoCapture and nothing else; prints
// {"frames": N, "seconds": T, "fps": N/T} (the yardstick of jav_track's frames per second).
#include <chrono>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: turbojav_decode_fps VIDEO\n");
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  cv::VideoCapture cap(argv[1]);
  if (!cap.isOpened()) {
    std::fprintf(stderr, "error: cannot open video '%s'\n", argv[1]);
    return 1;
  }
  cv::Mat frame;
  long n = 0;
  while (cap.read(frame)) ++n;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("{\"frames\": %ld, \"seconds\": %.6f, \"fps\": %.3f}\n", n, s, n / s);
  return n > 0 ? 0 : 1;
}
