// Plain images for stages that do not link OpenCV themselves, and float maps in formats
// other tools read: PFM and COLMAP's dense array .bin ("width&height&channels&" + float32).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace offsite {

struct ImageRgb8 {
  int width = 0, height = 0;
  std::vector<uint8_t> data;  // row-major RGB, top row first
  ImageRgb8() = default;
  ImageRgb8(int w, int h) : width(w), height(h), data(static_cast<size_t>(w) * h * 3, 0) {}
  uint8_t* At(int x, int y) { return &data[(static_cast<size_t>(y) * width + x) * 3]; }
  const uint8_t* At(int x, int y) const { return &data[(static_cast<size_t>(y) * width + x) * 3]; }
};

struct ImageF32 {
  int width = 0, height = 0, channels = 1;
  std::vector<float> data;  // row-major, interleaved channels, top row first
  ImageF32() = default;
  ImageF32(int w, int h, int c = 1, float fill = 0.f)
      : width(w), height(h), channels(c), data(static_cast<size_t>(w) * h * c, fill) {}
  float& At(int x, int y, int c = 0) {
    return data[(static_cast<size_t>(y) * width + x) * channels + c];
  }
  float At(int x, int y, int c = 0) const {
    return data[(static_cast<size_t>(y) * width + x) * channels + c];
  }
};

// PNG/JPEG by extension, written atomically; read images are converted to RGB.
void WriteImage(const std::string& path, const ImageRgb8& image);
ImageRgb8 ReadImageRgb8(const std::string& path);

// PFM (little-endian, bottom row first on disk as the format says), 1 or 3 channels.
void WritePfm(const std::string& path, const ImageF32& image);
ImageF32 ReadPfm(const std::string& path);

// COLMAP dense array (depth or normal maps): text header "W&H&C&" then channel-planar
// row-major float32, as COLMAP's Mat<float>::Write does (index = (c * H + y) * W + x).
void WriteColmapArray(const std::string& path, const ImageF32& image);
ImageF32 ReadColmapArray(const std::string& path);

// Maps a value in [0, 1] to a perceptual colour ramp (viridis-like); out-of-range clamps.
void Colormap(double t, uint8_t rgb[3]);

}  // namespace offsite
