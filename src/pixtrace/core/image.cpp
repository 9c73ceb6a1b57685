#include "pixtrace/core/image.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <half.h>
#include <ImfChannelList.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfFramesPerSecond.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <ImfThreading.h>
#include <png.h>
#include <stb_image.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/exr_attributes.h"
#include "pixtrace/core/files.h"

namespace pixtrace {

void setExrThreads(int threads) { Imf::setGlobalThreadCount(std::max(threads, 0)); }

float linearToSrgb(float v) {
  if (!(v > 0)) return 0;  // also maps NaN to 0
  if (v >= 1) return 1;
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.f / 2.4f) - 0.055f;
}

namespace {

// The 8-bit sRGB code of a linear value by lookup, exactly what lround(255 linearToSrgb(v))
// gives: threshold[c] is the smallest float whose code exceeds c (found by bisection over the
// positive floats' bit patterns, which are ordered like their values), and start[k] the code
// of k / kBuckets. Buckets are narrower than the narrowest code (1 / (255 * 12.92) near 0),
// so a lookup takes the bucket's code and steps past at most one or two thresholds.
class SrgbCodes {
 public:
  SrgbCodes() {
    for (int code = 1; code <= 255; ++code) {
      uint32_t low = 0, high = std::bit_cast<uint32_t>(1.f);  // code(low) < code <= code(high)
      while (high - low > 1) {
        uint32_t middle = low + (high - low) / 2;
        if (std::lround(255.f * linearToSrgb(std::bit_cast<float>(middle))) >= code) high = middle;
        else low = middle;
      }
      threshold_[code - 1] = std::bit_cast<float>(high);
    }
    threshold_[255] = INFINITY;
    for (int k = 0; k < kBuckets; ++k) start_[k] = refine(0, static_cast<float>(k) / kBuckets);
  }
  uint8_t operator()(float v) const {
    if (!(v > 0)) return 0;  // also NaN
    if (v >= 1) return 255;
    return refine(start_[static_cast<int>(v * kBuckets)], v);
  }

 private:
  static constexpr int kBuckets = 4096;
  uint8_t refine(int code, float v) const {
    while (threshold_[code] <= v) ++code;
    return static_cast<uint8_t>(code);
  }
  std::array<float, 256> threshold_{};
  std::array<uint8_t, kBuckets> start_{};
};

}  // namespace

uint8_t linearToSrgb8(float v) {
  static const SrgbCodes codes;
  return codes(v);
}

float srgbToLinear(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

namespace {

void insertAttribute(Imf::Header& header, const ExrAttribute& attribute) {
  if (const auto* text = std::get_if<std::string>(&attribute.value))
    header.insert(attribute.name, Imf::StringAttribute(*text));
  else if (const auto* number = std::get_if<int>(&attribute.value))
    header.insert(attribute.name, Imf::IntAttribute(*number));
  else
    header.insert(attribute.name, Imf::FloatAttribute(std::get<float>(attribute.value)));
}

}  // namespace

// zlib level of output EXR (ZIP) and PNG files. Level 1 writes a 256x256 frame's pair in
// about a third of the default's time (6 for OpenEXR) for files a few percent larger
// (bench_write; docs/RESULTS.md, issue 8): the write stage runs beside the filter on the
// same cores, so its time is the filter's.
constexpr int kOutputZipLevel = 1;

namespace {

// Encodes 8-bit RGB rows to `file` with libpng: zlib at kOutputZipLevel and the Sub filter
// on every row (libpng's adaptive choice among all five filters costs more than it saves
// here). Returns libpng's error message, or null on success. Plain C inside: libpng reports
// errors by longjmp, which must not cross objects with destructors.
thread_local char pngFailure[200];

// libpng's error callback: keeps the message for the caller's one line instead of libpng's own print.
[[noreturn]] void keepPngError(png_structp png, png_const_charp message) {
  std::snprintf(pngFailure, sizeof pngFailure, "%s", message);
  png_longjmp(png, 1);
}

void ignorePngWarning(png_structp, png_const_charp) {}

const char* encodePng(FILE* file, int width, int height, unsigned char** rows) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, keepPngError, ignorePngWarning);
  if (!png) return "out of memory";
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return "out of memory";
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return pngFailure;
  }
  png_init_io(png, file);
  png_set_compression_level(png, kOutputZipLevel);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
  png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return nullptr;
}

}  // namespace

// What every output image says about itself: who wrote it, its primaries, its frame rate.
void insertStandardExrAttributes(Imf::Header& header, double framesPerSecond) {
  header.insert("software", Imf::StringAttribute(kSoftwareName));
  Imf::addChromaticities(header, Imf::Chromaticities());  // the default is Rec. 709 / sRGB, D65
  if (framesPerSecond > 0) Imf::addFramesPerSecond(header, Imf::guessExactFps(framesPerSecond));
}

void writeExr(const std::string& path, const Image& image, const std::vector<ExrAttribute>& attributes,
              double framesPerSecond, ExrPixels pixels) {
  writeAtomically(path, [&](const std::string& tmp) {
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    header.zipCompressionLevel() = kOutputZipLevel;
    insertStandardExrAttributes(header, framesPerSecond);
    for (const ExrAttribute& attribute : attributes) insertAttribute(header, attribute);
    const char* names[4] = {"R", "G", "B", "A"};
    Imf::FrameBuffer fb;
    // A scanline file's slices must have its channels' type: half channels are written from a half copy.
    std::vector<half> halves;
    if (pixels == ExrPixels::Half) halves.assign(image.rgba.begin(), image.rgba.end());
    const Imf::PixelType type = pixels == ExrPixels::Half ? Imf::HALF : Imf::FLOAT;
    const size_t bytes = pixels == ExrPixels::Half ? sizeof(half) : sizeof(float);
    char* base = pixels == ExrPixels::Half ? reinterpret_cast<char*>(halves.data())
                                           : reinterpret_cast<char*>(const_cast<float*>(image.rgba.data()));
    for (int c = 0; c < 4; ++c) {
      header.channels().insert(names[c], Imf::Channel(type));
      fb.insert(names[c], Imf::Slice(type, base + c * bytes, 4 * bytes, 4 * bytes * image.width));
    }
    Imf::OutputFile file(tmp.c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(image.height);
  });
}

Image roundedTo(ExrPixels pixels, const Image& image) {
  Image rounded = image;
  if (pixels == ExrPixels::Half)
    for (float& v : rounded.rgba) v = static_cast<float>(half(v));
  return rounded;
}

void writePng(const std::string& path, const Image& image) {
  std::vector<unsigned char> bytes(image.pixelCount() * 3);
  for (size_t i = 0; i < image.pixelCount(); ++i)
    for (int c = 0; c < 3; ++c)
      bytes[3 * i + c] = linearToSrgb8(image.rgba[4 * i + c]);
  std::vector<unsigned char*> rows(static_cast<size_t>(image.height));
  for (int y = 0; y < image.height; ++y) rows[y] = bytes.data() + static_cast<size_t>(y) * image.width * 3;
  writeAtomically(path, [&](const std::string& tmp) {
    FILE* file = std::fopen(tmp.c_str(), "wb");
    if (!file) throw Error(path, std::string("cannot write PNG (") + std::strerror(errno) + ")");
    const char* failure = encodePng(file, image.width, image.height, rows.data());
    bool flushed = std::fflush(file) == 0;
    int error = errno;
    bool closed = std::fclose(file) == 0;
    if (failure) throw Error(path, std::string("cannot write PNG (") + failure + ")");
    if (!flushed || !closed) throw Error(path, std::string("cannot write PNG (") + std::strerror(error) + ")");
  });
}

static Image readExr(const std::string& path) {
  try {
    Imf::InputFile file(path.c_str());
    Imath::Box2i dw = file.header().dataWindow();
    Image image(dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1);
    const char* names[4] = {"R", "G", "B", "A"};
    if (!file.header().channels().findChannel("R")) throw Error(path, "EXR has no R channel");
    Imf::FrameBuffer fb;
    char* base = reinterpret_cast<char*>(image.rgba.data()) -
                 (static_cast<ptrdiff_t>(dw.min.x) + static_cast<ptrdiff_t>(dw.min.y) * image.width) * 4 * sizeof(float);
    // Absent channels are filled by OpenEXR: colour with 0 (then copied from R below), alpha with 1.
    for (int c = 0; c < 4; ++c)
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), 4 * sizeof(float),
                                     4 * sizeof(float) * image.width, 1, 1, c == 3 ? 1.0 : 0.0));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    bool grey = !file.header().channels().findChannel("G") || !file.header().channels().findChannel("B");
    if (grey)
      for (size_t i = 0; i < image.pixelCount(); ++i) image.rgba[4 * i + 1] = image.rgba[4 * i + 2] = image.rgba[4 * i];
    return image;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path, std::string("cannot read EXR (") + e.what() + ")");
  }
}

Image readImage(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error(path, "file does not exist");
  std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".exr" || ext == ".EXR") return readExr(path);
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 4);
  if (!data) throw Error(path, std::string("cannot read image (") + stbi_failure_reason() + ")");
  Image image(w, h);
  for (size_t i = 0; i < image.pixelCount(); ++i) {
    for (int c = 0; c < 3; ++c) image.rgba[4 * i + c] = srgbToLinear(data[4 * i + c] / 255.f);
    image.rgba[4 * i + 3] = data[4 * i + 3] / 255.f;
  }
  stbi_image_free(data);
  return image;
}

}  // namespace pixtrace
