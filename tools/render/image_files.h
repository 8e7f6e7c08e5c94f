#pragma once

#include <cstdint>
#include <string>
#include <vector>

struct GifFileType;

namespace ddpgfd::render {

// An 8-bit RGB image, rows top to bottom.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;  // width * height * 3
};

// Writes `image` as a PNG (libpng); throws StartupError naming the file.
void WritePng(const std::string& path, const RgbImage& image);

// An animated GIF (giflib), written frame by frame: each frame gets its own
// 256-colour palette (giflib's median-cut quantiser) and a delay in
// hundredths of a second; the animation loops.
class GifWriter {
 public:
  GifWriter(const std::string& path, int width, int height);  // throws StartupError
  ~GifWriter();
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;

  void AddFrame(const RgbImage& image, int delay_cs);  // throws StartupError
  // Finishes the file (the destructor does when not called); throws StartupError.
  void Close();
  int frames() const { return frames_; }

 private:
  std::string path_;
  int width_, height_;
  GifFileType* gif_ = nullptr;
  int frames_ = 0;
  std::vector<uint8_t> r_, g_, b_, indices_;
};

}  // namespace ddpgfd::render
