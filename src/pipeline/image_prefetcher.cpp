#include "pipeline/image_prefetcher.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include <opencv2/imgcodecs.hpp>

namespace tdvio {

cv::Mat ReadGrayImage(const std::string& path) {
  try {
    // IMREAD_GRAYSCALE decodes a grey PNG directly (a colour one is converted); no
    // IMREAD_REDUCED_*: the front ends need full resolution.
    return cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception&) {
    return cv::Mat();  // a decoder that throws on a corrupt file: unreadable, as imread's empty
  }
}

namespace {

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

ImagePrefetcher::ImagePrefetcher(std::vector<std::string> paths, std::size_t depth)
    : paths_(std::move(paths)), queue_(std::max<std::size_t>(depth, 1)) {
  worker_ = std::thread([this] { Work(); });
}

ImagePrefetcher::~ImagePrefetcher() {
  queue_.Close();  // a Push waiting for room returns false: the worker ends
  if (worker_.joinable()) worker_.join();
}

void ImagePrefetcher::Work() {
  for (const std::string& path : paths_) {
    const auto t0 = std::chrono::steady_clock::now();
    Decoded d;
    d.gray = ReadGrayImage(path);
    d.decode_s = SecondsSince(t0);
    if (!queue_.Push(std::move(d))) return;
  }
  queue_.Close();  // all delivered: Take of a later path decodes it itself
}

cv::Mat ImagePrefetcher::Take(const std::string& path, double* decode_s) {
  const auto ahead = std::find(paths_.begin() + static_cast<std::ptrdiff_t>(next_), paths_.end(), path);
  if (ahead != paths_.end()) {
    const std::size_t target = static_cast<std::size_t>(ahead - paths_.begin());
    while (next_ <= target) {
      std::optional<Decoded> d = queue_.Pop();
      if (!d) break;  // closed early (cannot happen while this object lives; be safe)
      if (next_++ == target) {
        if (decode_s) *decode_s = d->decode_s;
        return std::move(d->gray);
      }
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  cv::Mat gray = ReadGrayImage(path);
  ++decoded_by_caller_;
  if (decode_s) *decode_s = SecondsSince(t0);
  return gray;
}

}  // namespace tdvio
