#include "pixtrace/core/image.h"

#include <cmath>
#include <filesystem>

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
#include <stb_image.h>
#include <stb_image_write.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/exr_attributes.h"
#include "pixtrace/core/files.h"

namespace pixtrace {

float linearToSrgb(float v) {
  if (!(v > 0)) return 0;  // also maps NaN to 0
  if (v >= 1) return 1;
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.f / 2.4f) - 0.055f;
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
// about a third of the default's time (6 for OpenEXR, 8 for stb) for files a few percent
// larger (bench_write; docs/RESULTS.md, issue 8): the write stage runs beside the filter
// on the same cores, so its time is the filter's.
constexpr int kOutputZipLevel = 1;

// What every output image says about itself: who wrote it, its primaries, its frame rate.
void insertStandardExrAttributes(Imf::Header& header, double framesPerSecond) {
  header.insert("software", Imf::StringAttribute(kSoftwareName));
  Imf::addChromaticities(header, Imf::Chromaticities());  // the default is Rec. 709 / sRGB, D65
  if (framesPerSecond > 0) Imf::addFramesPerSecond(header, Imf::guessExactFps(framesPerSecond));
}

void writeExr(const std::string& path, const Image& image, const std::vector<ExrAttribute>& attributes,
              double framesPerSecond) {
  writeAtomically(path, [&](const std::string& tmp) {
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    header.zipCompressionLevel() = kOutputZipLevel;
    insertStandardExrAttributes(header, framesPerSecond);
    for (const ExrAttribute& attribute : attributes) insertAttribute(header, attribute);
    const char* names[4] = {"R", "G", "B", "A"};
    Imf::FrameBuffer fb;
    char* base = reinterpret_cast<char*>(const_cast<float*>(image.rgba.data()));
    for (int c = 0; c < 4; ++c) {
      header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), 4 * sizeof(float),
                                     4 * sizeof(float) * image.width));
    }
    Imf::OutputFile file(tmp.c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(image.height);
  });
}

void writePng(const std::string& path, const Image& image) {
  std::vector<unsigned char> bytes(image.pixelCount() * 3);
  for (size_t i = 0; i < image.pixelCount(); ++i)
    for (int c = 0; c < 3; ++c)
      bytes[3 * i + c] = static_cast<unsigned char>(std::lround(255.f * linearToSrgb(image.rgba[4 * i + c])));
  stbi_write_png_compression_level = kOutputZipLevel;  // the same value every time: no race between writer threads
  writeAtomically(path, [&](const std::string& tmp) {
    if (!stbi_write_png(tmp.c_str(), image.width, image.height, 3, bytes.data(), image.width * 3))
      throw Error(path, "cannot write PNG");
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
