// Decodes a sequence's images ahead of the front end on a thread of its own (the first
// stage of the replay pipeline: PNG decoding costs a few ms per 752x480 frame, as much as
// the KLT tracking itself). The images come out in the order of the path list; a caller
// that skips paths gets the later ones, and one that asks for a path not ahead in the list
// gets it decoded on its own thread. The thread is joined by the destructor.
#pragma once

#include <cstddef>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/bounded_queue.h"

namespace tdvio {

/// cv::imread as 8-bit grey (a colour file is converted); empty when the file is missing or
/// cannot be decoded (a decoder exception included). Thread-safe.
cv::Mat ReadGrayImage(const std::string& path);

class ImagePrefetcher {
 public:
  /// Starts decoding paths[0], paths[1], ... keeping at most `depth` (>= 1) decoded images
  /// waiting.
  ImagePrefetcher(std::vector<std::string> paths, std::size_t depth);
  ~ImagePrefetcher();
  ImagePrefetcher(const ImagePrefetcher&) = delete;
  ImagePrefetcher& operator=(const ImagePrefetcher&) = delete;

  /// The grey image of `path` (empty if unreadable, as ReadGrayImage). Decoded images of
  /// the paths before it in the list are discarded. *decode_s (optional) receives the time
  /// spent decoding this image, on whichever thread did it.
  cv::Mat Take(const std::string& path, double* decode_s = nullptr);

  /// Images decoded on this object's thread, and those the caller had to decode itself.
  std::size_t prefetched() const { return next_; }
  std::size_t decoded_by_caller() const { return decoded_by_caller_; }

 private:
  struct Decoded {
    cv::Mat gray;
    double decode_s = 0;
  };
  void Work();

  const std::vector<std::string> paths_;
  BoundedQueue<Decoded> queue_;
  std::size_t next_ = 0;  ///< index in paths_ of the next image the queue delivers
  std::size_t decoded_by_caller_ = 0;
  std::thread worker_;
};

}  // namespace tdvio
