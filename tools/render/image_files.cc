#include "tools/render/image_files.h"

#include <gif_lib.h>
#include <png.h>

#include <array>
#include <cstdio>
#include <memory>

#include "common/error.h"

namespace ddpgfd::render {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

std::string GifError(const std::string& path, int code) {
  const char* text = GifErrorString(code);
  return "render: " + path + ": " + (text != nullptr ? text : "GIF error " + std::to_string(code));
}

}  // namespace

void WritePng(const std::string& path, const RgbImage& image) {
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "wb"));
  if (!file) throw StartupError("render: cannot write " + path);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    throw StartupError("render: libpng could not start for " + path);
  }
  // libpng reports errors by longjmp to here (no C++ object lives across it).
  if (setjmp(png_jmpbuf(png))) {  // NOLINT(cert-err52-cpp): libpng's own error protocol
    png_destroy_write_struct(&png, &info);
    throw StartupError("render: libpng failed writing " + path);
  }
  png_init_io(png, file.get());
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 3);  // frames are many: fast over small
  png_write_info(png, info);
  const size_t stride = static_cast<size_t>(image.width) * 3;
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png, image.pixels.data() + static_cast<size_t>(y) * stride);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fflush(file.get()) != 0) throw StartupError("render: cannot write " + path);
}

GifWriter::GifWriter(const std::string& path, int width, int height) : path_(path), width_(width), height_(height) {
  int error = 0;
  gif_ = EGifOpenFileName(path.c_str(), false, &error);
  if (gif_ == nullptr) throw StartupError(GifError(path, error));
  EGifSetGifVersion(gif_, true);  // GIF89a: delays and the loop extension
  bool ok = EGifPutScreenDesc(gif_, width, height, 8, 0, nullptr) == GIF_OK;
  // NETSCAPE2.0: loop forever.
  static constexpr std::array<GifByteType, 11> kNetscape{'N', 'E', 'T', 'S', 'C', 'A', 'P', 'E', '2', '.', '0'};
  static constexpr std::array<GifByteType, 3> kLoop{1, 0, 0};
  ok = ok && EGifPutExtensionLeader(gif_, APPLICATION_EXT_FUNC_CODE) == GIF_OK &&
       EGifPutExtensionBlock(gif_, static_cast<int>(kNetscape.size()), kNetscape.data()) == GIF_OK &&
       EGifPutExtensionBlock(gif_, static_cast<int>(kLoop.size()), kLoop.data()) == GIF_OK &&
       EGifPutExtensionTrailer(gif_) == GIF_OK;
  if (!ok) {
    const int code = gif_->Error;
    EGifCloseFile(gif_, &error);
    gif_ = nullptr;
    throw StartupError(GifError(path, code));
  }
  const auto n = static_cast<size_t>(width) * static_cast<size_t>(height);
  r_.resize(n);
  g_.resize(n);
  b_.resize(n);
  indices_.resize(n);
}

GifWriter::~GifWriter() {
  if (gif_ != nullptr) {
    int error = 0;
    EGifCloseFile(gif_, &error);
  }
}

void GifWriter::AddFrame(const RgbImage& image, int delay_cs) {
  if (gif_ == nullptr) throw StartupError("render: " + path_ + " is closed");
  if (image.width != width_ || image.height != height_) throw StartupError("render: a frame of another size for " + path_);
  for (size_t i = 0; i < r_.size(); ++i) {
    r_[i] = image.pixels[3 * i];
    g_[i] = image.pixels[3 * i + 1];
    b_[i] = image.pixels[3 * i + 2];
  }
  std::unique_ptr<ColorMapObject, void (*)(ColorMapObject*)> palette(GifMakeMapObject(256, nullptr), GifFreeMapObject);
  if (!palette) throw StartupError("render: out of memory for " + path_);
  int colours = 256;
  if (GifQuantizeBuffer(static_cast<unsigned>(width_), static_cast<unsigned>(height_), &colours, r_.data(), g_.data(),
                        b_.data(), indices_.data(), palette->Colors) != GIF_OK) {
    throw StartupError("render: could not quantise a frame of " + path_);
  }
  GraphicsControlBlock gcb{};
  gcb.DisposalMode = DISPOSE_DO_NOT;
  gcb.UserInputFlag = false;
  gcb.DelayTime = delay_cs;
  gcb.TransparentColor = NO_TRANSPARENT_COLOR;
  std::array<GifByteType, 4> extension{};
  const size_t length = EGifGCBToExtension(&gcb, extension.data());
  bool ok = EGifPutExtension(gif_, GRAPHICS_EXT_FUNC_CODE, static_cast<int>(length), extension.data()) == GIF_OK &&
            EGifPutImageDesc(gif_, 0, 0, width_, height_, false, palette.get()) == GIF_OK;
  for (int y = 0; ok && y < height_; ++y) {
    ok = EGifPutLine(gif_, indices_.data() + static_cast<size_t>(y) * static_cast<size_t>(width_), width_) == GIF_OK;
  }
  if (!ok) throw StartupError(GifError(path_, gif_->Error));
  ++frames_;
}

void GifWriter::Close() {
  if (gif_ == nullptr) return;
  int error = 0;
  const int rc = EGifCloseFile(gif_, &error);
  gif_ = nullptr;
  if (rc != GIF_OK) throw StartupError(GifError(path_, error));
}

}  // namespace ddpgfd::render
