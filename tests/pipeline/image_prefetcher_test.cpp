#include "pipeline/image_prefetcher.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "io/temp_dir.h"

namespace tdvio {
namespace {

// Five small PNGs, image i filled with grey level 10 * (i + 1).
std::vector<std::string> WriteImages(const testing::TempDir& tmp) {
  std::vector<std::string> paths;
  for (int i = 0; i < 5; ++i) {
    paths.push_back(tmp.File("img" + std::to_string(i) + ".png"));
    cv::imwrite(paths.back(), cv::Mat(12, 16, CV_8UC1, cv::Scalar(10 * (i + 1))));
  }
  return paths;
}

int Grey(const cv::Mat& m) { return m.empty() ? -1 : m.at<unsigned char>(0, 0); }

TEST(ImagePrefetcher, DeliversTheImagesInOrderAndSkipsForward) {
  testing::TempDir tmp;
  ASSERT_FALSE(tmp.path().empty());
  const std::vector<std::string> paths = WriteImages(tmp);
  ImagePrefetcher pre(paths, 2);
  double decode_s = -1;
  EXPECT_EQ(Grey(pre.Take(paths[0], &decode_s)), 10);
  EXPECT_GE(decode_s, 0.0);
  EXPECT_EQ(Grey(pre.Take(paths[1])), 20);
  EXPECT_EQ(Grey(pre.Take(paths[3])), 40);  // paths[2] skipped: discarded
  EXPECT_EQ(pre.prefetched(), 4u);
  // Back to an earlier path: not ahead any more, decoded by the caller.
  EXPECT_EQ(Grey(pre.Take(paths[2])), 30);
  EXPECT_EQ(pre.decoded_by_caller(), 1u);
  EXPECT_EQ(Grey(pre.Take(paths[4])), 50);
  EXPECT_EQ(pre.decoded_by_caller(), 1u);
}

TEST(ImagePrefetcher, MissingOrCorruptFilesComeOutEmpty) {
  testing::TempDir tmp;
  ASSERT_FALSE(tmp.path().empty());
  const std::string corrupt = tmp.Write("corrupt.png", "\x89PNG not really");
  const std::string missing = tmp.File("missing.png");
  ImagePrefetcher pre({missing, corrupt}, 4);
  EXPECT_TRUE(pre.Take(missing).empty());
  EXPECT_TRUE(pre.Take(corrupt).empty());
  EXPECT_TRUE(ReadGrayImage(missing).empty());
}

TEST(ImagePrefetcher, DestroyedBeforeTheImagesAreTakenJoinsCleanly) {
  testing::TempDir tmp;
  ASSERT_FALSE(tmp.path().empty());
  const std::vector<std::string> paths = WriteImages(tmp);
  {
    ImagePrefetcher pre(paths, 1);
    EXPECT_EQ(Grey(pre.Take(paths[0])), 10);
  }  // the worker waits on a full queue: the destructor must wake and join it
  SUCCEED();
}

}  // namespace
}  // namespace tdvio
