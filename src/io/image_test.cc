#include "io/image.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/io_test_util.h"
#include "util/output_path.h"

namespace slamdb {
namespace {

using ::testing::HasSubstr;
using testing_util::TempDir;

// A textured test image (so that codecs have real data to encode).
cv::Mat Pattern(int rows, int cols, int type) {
  cv::Mat m(rows, cols, type);
  cv::randu(m, cv::Scalar::all(0),
            cv::Scalar::all(type == CV_16UC1 ? 65535 : 255));
  return m;
}

double MaxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_INF);
}

TEST(ReadGreyImage, GreyPngIsExact) {
  TempDir dir;
  const cv::Mat grey = Pattern(48, 64, CV_8UC1);
  const std::string path = dir.Path("grey.png");
  ASSERT_TRUE(cv::imwrite(path, grey));
  cv::Mat out;
  std::string error = "stale";
  ASSERT_TRUE(ReadGreyImage(path, &out, &error));
  EXPECT_EQ(error, "");
  EXPECT_EQ(out.type(), CV_8UC1);
  EXPECT_EQ(MaxAbsDiff(out, grey), 0);
}

TEST(ReadGreyImage, ColourIsConvertedToGrey) {
  TempDir dir;
  const cv::Mat bgr = Pattern(30, 40, CV_8UC3);
  cv::Mat expected;
  cv::cvtColor(bgr, expected, cv::COLOR_BGR2GRAY);
  const std::string path = dir.Path("colour.png");
  ASSERT_TRUE(cv::imwrite(path, bgr));
  cv::Mat out;
  std::string error;
  ASSERT_TRUE(ReadGreyImage(path, &out, &error)) << error;
  EXPECT_EQ(out.type(), CV_8UC1);
  EXPECT_EQ(MaxAbsDiff(out, expected), 0);

  cv::Mat bgra;
  cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
  const std::string alpha = dir.Path("alpha.png");
  ASSERT_TRUE(cv::imwrite(alpha, bgra));
  ASSERT_TRUE(ReadGreyImage(alpha, &out, &error)) << error;
  EXPECT_EQ(MaxAbsDiff(out, expected), 0);
}

TEST(ReadGreyImage, SixteenBitIsScaledTo8Bit) {
  TempDir dir;
  cv::Mat deep(2, 3, CV_16UC1);
  deep.at<uint16_t>(0, 0) = 0;
  deep.at<uint16_t>(0, 1) = 255;     // 0.996 -> 1
  deep.at<uint16_t>(0, 2) = 0x1234;  // 18.2 -> 18
  deep.at<uint16_t>(1, 0) = 0x8000;  // 128
  deep.at<uint16_t>(1, 1) = 0xFF00;  // 255
  deep.at<uint16_t>(1, 2) = 0xFFFF;  // 255.996 -> 255 (saturated)
  const std::string path = dir.Path("deep.png");
  ASSERT_TRUE(cv::imwrite(path, deep));
  cv::Mat out;
  std::string error;
  ASSERT_TRUE(ReadGreyImage(path, &out, &error)) << error;
  ASSERT_EQ(out.type(), CV_8UC1);
  EXPECT_EQ(out.at<uint8_t>(0, 0), 0);
  EXPECT_EQ(out.at<uint8_t>(0, 1), 1);
  EXPECT_EQ(out.at<uint8_t>(0, 2), 18);
  EXPECT_EQ(out.at<uint8_t>(1, 0), 128);
  EXPECT_EQ(out.at<uint8_t>(1, 1), 255);
  EXPECT_EQ(out.at<uint8_t>(1, 2), 255);
}

TEST(ReadGreyImage, JpegIsRead) {
  TempDir dir;
  const cv::Mat grey = Pattern(64, 64, CV_8UC1);
  const std::string path = dir.Path("a.jpg");
  ASSERT_TRUE(cv::imwrite(path, grey));
  cv::Mat out;
  std::string error;
  ASSERT_TRUE(ReadGreyImage(path, &out, &error)) << error;
  EXPECT_EQ(out.size(), grey.size());
}

TEST(ReadGreyImage, MissingEmptyAndFolderFail) {
  TempDir dir;
  cv::Mat out;
  std::string error;
  EXPECT_FALSE(ReadGreyImage(dir.Path("none.png"), &out, &error));
  EXPECT_EQ(error, "no such file");
  EXPECT_FALSE(ReadGreyImage(dir.Write("empty.png", ""), &out, &error));
  EXPECT_EQ(error, "empty file (0 bytes)");
  EXPECT_FALSE(ReadGreyImage(dir.path(), &out, &error));
  EXPECT_EQ(error, "is a folder, not an image");
  EXPECT_FALSE(ReadGreyImage(dir.Write("text.png", "not an image at all"), &out,
                             &error));
  EXPECT_THAT(error, HasSubstr("cannot decode"));
}

// Writes `image` with `ext`, then keeps only the first half of the bytes.
std::string WriteTruncated(const TempDir& dir, const cv::Mat& image,
                           const std::string& ext) {
  std::vector<uchar> bytes;
  EXPECT_TRUE(cv::imencode(ext, image, bytes));
  const std::string path = dir.Path("truncated" + ext);
  dir.Write("truncated" + ext,
            std::string(bytes.begin(), bytes.begin() + bytes.size() / 2));
  return path;
}

TEST(ReadGreyImage, TruncatedPngFails) {
  TempDir dir;
  const std::string path =
      WriteTruncated(dir, Pattern(120, 160, CV_8UC1), ".png");
  cv::Mat out;
  std::string error;
  EXPECT_FALSE(ReadGreyImage(path, &out, &error));
  EXPECT_THAT(error, HasSubstr("cannot decode"));
}

TEST(ReadGreyImage, TruncatedJpegFails) {
  TempDir dir;
  const std::string path =
      WriteTruncated(dir, Pattern(120, 160, CV_8UC3), ".jpg");
  // OpenCV itself decodes it (with grey filler rows), which is why the
  // reader checks the markers.
  EXPECT_FALSE(cv::imread(path, cv::IMREAD_UNCHANGED).empty());
  cv::Mat out;
  std::string error;
  EXPECT_FALSE(ReadGreyImage(path, &out, &error));
  EXPECT_EQ(error, "truncated JPEG (no end-of-image marker)");
}

}  // namespace
}  // namespace slamdb
