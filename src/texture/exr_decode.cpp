// OpenEXR textures with OpenEXR's own library, as OpenImageIO 2.4's reader (exrinput.cpp) decodes
// them (texture/direct_decode.h): the first part's level 0 over its data window, the channels in
// OpenImageIO's order (by layer; R, G, B, … before A; the X/Y/Z order for a layer with X and Y or
// Z) and the first four kept, half kept as half when every channel is half and float otherwise, linear; the
// layout an environment declares read from the same attributes.
//
// Not reproduced, so left to the module: deep files, subsampled or UINT channels, and every file
// OpenEXR throws on (the module then says what is wrong).
#include <Iex.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfEnvmapAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <strings.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <functional>
#include <map>
#include <optional>
#include <cstring>
#include <vector>

#include "core/checked_math.h"
#include "texture/direct_decode.h"
#include "texture/image_checks.h"

namespace glint {

namespace {

// The encoded bytes as OpenEXR's input stream; a read past the end throws as a file's would.
class MemoryStream final : public Imf::IStream {
 public:
  explicit MemoryStream(const std::vector<unsigned char>& bytes) : Imf::IStream("<memory>"), bytes_(bytes) {}
  bool read(char c[], int n) override {
    if (n < 0 || pos_ > bytes_.size() || size_t(n) > bytes_.size() - pos_) throw Iex::InputExc("Early end of file.");
    std::memcpy(c, bytes_.data() + pos_, size_t(n));
    pos_ += size_t(n);
    return pos_ < bytes_.size();
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = size_t(std::min<uint64_t>(pos, bytes_.size() + 1)); }  // past the end: the next read throws

 private:
  const std::vector<unsigned char>& bytes_;
  size_t pos_ = 0;
};

// OpenImageIO's canonical channel order within a layer (ChanNameHolder::compute_special_index and
// its X/Y/Z variant), compared without case; a name not listed sorts after all listed ones.
int specialIndex(const std::string& name, bool xyz) {
  static const std::array<const char*, 20> usual = {"R", "Red", "G", "Green", "B", "Blue", "Y", "real", "imag", "A",
                                                    "Alpha", "AR", "RA", "AG", "GA", "AB", "BA", "Z", "Depth", "Zback"};
  static const std::array<const char*, 21> positional = {"R", "Red", "G", "Green", "B", "Blue", "X", "Y", "Z", "real", "imag",
                                                         "A", "Alpha", "AR", "RA", "AG", "GA", "AB", "BA", "Depth", "Zback"};
  const auto find = [&](const auto& list) {
    for (size_t i = 0; i < list.size(); ++i)
      if (strcasecmp(name.c_str(), list[i]) == 0) return int(i);
    return 10000;
  };
  return xyz ? find(positional) : find(usual);
}

struct ExrChannel {
  std::string name;  // full: "diffuse.R"
  Imf::PixelType type = Imf::HALF;
  std::string layer, suffix;  // "diffuse.", "R"
  int special = 0;
};

// The channels as OpenImageIO 2.4 presents them (OpenEXRInput::PartInfo::query_channels): by
// layer (the name up to its last dot, dot included; "" first), and within a layer by the special
// index of the rest, then by the rest itself. Names are unique within a part, so the order is
// total. Empty where OpenImageIO fails: no channels, or one subsampled. O(n log n) in the channels
// (a hostile header may list thousands).
std::vector<ExrChannel> channelsInOrder(const Imf::Header& header) {
  std::vector<ExrChannel> all;
  std::map<std::string, std::pair<bool, bool>> positional;  // layer → (has X, has Y or Z)
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
    if (it.channel().xSampling != 1 || it.channel().ySampling != 1) return {};
    const std::string name = it.name();
    const size_t dot = name.find_last_of('.');
    ExrChannel c{name, it.channel().type, dot == std::string::npos ? std::string() : name.substr(0, dot + 1), "", 0};
    c.suffix = name.substr(c.layer.size());
    auto& [x, yz] = positional[c.layer];
    x |= strcasecmp(c.suffix.c_str(), "X") == 0;
    yz |= strcasecmp(c.suffix.c_str(), "Y") == 0 || strcasecmp(c.suffix.c_str(), "Z") == 0;
    all.push_back(std::move(c));
  }
  for (ExrChannel& c : all) c.special = specialIndex(c.suffix, positional[c.layer].first && positional[c.layer].second);
  std::sort(all.begin(), all.end(), [](const ExrChannel& a, const ExrChannel& b) {
    if (a.layer != b.layer) return a.layer < b.layer;
    return a.special != b.special ? a.special < b.special : a.suffix < b.suffix;
  });
  return all;
}

struct ExrPlan {
  bool covered = false;
  int width = 0, height = 0, channels = 0;
  TexelFormat format = TexelFormat::Half;
  std::vector<ExrChannel> kept;  // in OpenImageIO's order, at most four
};

// The data window's size, or {0, 0} outside 1…kMaxTextureSide per side (the module says why).
std::pair<int, int> windowSize(const Imf::Header& header) {
  const Imath::Box2i dw = header.dataWindow();
  const int64_t width = int64_t(dw.max.x) - dw.min.x + 1, height = int64_t(dw.max.y) - dw.min.y + 1;
  if (width < 1 || height < 1 || width > kMaxTextureSide || height > kMaxTextureSide) return {0, 0};
  return {int(width), int(height)};
}

bool isDeep(const Imf::Header& header) { return header.hasType() && strncasecmp(header.type().c_str(), "deep", 4) == 0; }

ExrPlan planExr(const Imf::Header& header) {
  ExrPlan p;
  const auto [width, height] = windowSize(header);
  const std::vector<ExrChannel> all = channelsInOrder(header);
  if (isDeep(header) || width == 0 || all.empty()) return p;
  bool allHalf = true;
  for (const ExrChannel& c : all) {
    if (c.type == Imf::UINT) return p;  // OpenImageIO normalises UINT to float: not reproduced
    allHalf &= c.type == Imf::HALF;
  }
  p.width = width;
  p.height = height;
  p.channels = std::min(int(all.size()), 4);
  p.format = allHalf ? TexelFormat::Half : TexelFormat::Float;  // a half channel among float ones reads as float
  p.kept.assign(all.begin(), all.begin() + p.channels);
  p.covered = uint64_t(p.width) * uint64_t(p.height) * uint64_t(p.channels) * texelBytes(p.format) <= kMaxTextureBytes;
  return p;
}

// OpenImageIO's "textureformat" (from the envmap attribute, unless a string attribute of that
// name says otherwise) or "glint:envmap", as the module's declaredEnvironmentLayout reads them.
std::string declaredLayout(const Imf::Header& header) {
  const auto text = [&](const char* name) {
    const auto* a = header.findTypedAttribute<Imf::StringAttribute>(name);
    return a ? a->value() : std::string();
  };
  const std::string glint = text("glint:envmap");
  if (glint == "latlong" || glint == "cube" || glint == "sphere" || glint == "healpix") return glint;
  std::string format = text("textureformat");
  if (format.empty())
    if (const auto* envmap = header.findTypedAttribute<Imf::EnvmapAttribute>("envmap"))
      format = envmap->value() == Imf::ENVMAP_CUBE ? "CubeFace Environment" : "LatLong Environment";
  if (format == "LatLong Environment") return "latlong";
  if (format == "CubeFace Environment") return "cube";
  return "";
}

// Rows y0…y1 of level 0 of the first part's channels `names` into `out` (the whole data window,
// interleaved as `type`: OpenEXR converts half to float exactly); false on any exception OpenEXR
// throws (a truncated or corrupt file).
bool readRows(Imf::InputFile& in, const std::vector<std::string>& names, Imf::PixelType type, void* out, int y0, int y1) {
  try {
    const Imath::Box2i dw = in.header().dataWindow();
    const size_t bytes = type == Imf::HALF ? 2 : 4, xStride = bytes * names.size();
    const size_t yStride = xStride * size_t(int64_t(dw.max.x) - dw.min.x + 1);
    Imf::FrameBuffer frame;
    for (size_t c = 0; c < names.size(); ++c)
      frame.insert(names[c], Imf::Slice::Make(type, static_cast<char*>(out) + c * bytes, dw, xStride, yStride));
    in.setFrameBuffer(frame);
    in.readPixels(y0, y1);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

// The header read from memory, or nullptr where OpenEXR throws on it.
std::unique_ptr<Imf::InputFile> openExr(MemoryStream& stream) {
  try {
    return std::make_unique<Imf::InputFile>(stream, 0);  // 0: no OpenEXR threads (one decode; Glint's threads elsewhere)
  } catch (const std::exception&) {
    return nullptr;
  }
}

// The whole data window of `names` into `out`. A large image is read in bands of 256 rows — a
// multiple of every compression's chunk (1, 16, 32 or 256 scanlines), so no chunk is decoded twice
// — each band through an InputFile of its own over the same bytes (one InputFile reads under a
// lock), on Glint's threads: OpenEXR's own pool would run beside them, past --threads. Every row
// is written by one band, so the texels are the same whatever the thread count.
bool readChannels(const std::vector<unsigned char>& bytes, Imf::InputFile& first, const std::vector<std::string>& names, Imf::PixelType type,
                  void* out) {
  const Imath::Box2i dw = first.header().dataWindow();
  const int64_t rows = int64_t(dw.max.y) - dw.min.y + 1, width = int64_t(dw.max.x) - dw.min.x + 1;
  constexpr int64_t kBand = 256, kParallelPixels = int64_t(1) << 20;
  const int64_t bands = (rows + kBand - 1) / kBand;
  if (bands < 2 || rows * width < kParallelPixels) return readRows(first, names, type, out, dw.min.y, dw.max.y);
  std::atomic<bool> ok{true};
  tbb::parallel_for(int64_t(0), bands, [&](int64_t band) {
    if (!ok.load(std::memory_order_relaxed)) return;
    const int y0 = int(dw.min.y + band * kBand), y1 = int(std::min<int64_t>(dw.min.y + (band + 1) * kBand - 1, dw.max.y));
    MemoryStream stream(bytes);
    const std::unique_ptr<Imf::InputFile> own = band == 0 ? nullptr : openExr(stream);
    if ((band != 0 && !own) || !readRows(band == 0 ? first : *own, names, type, out, y0, y1)) ok = false;
  });
  return ok;
}

}  // namespace

std::shared_ptr<const TextureImage> decodeExrDirectly(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                                      bool asColor, const SourceLocation& where, const LoadContext& context) {
  (void)asColor;  // half and float data are linear under `Auto` whatever the file says: only 8-bit is encoded
  if (!isExr(bytes)) return nullptr;
  MemoryStream stream(bytes);
  const std::unique_ptr<Imf::InputFile> in = openExr(stream);
  if (!in) return nullptr;
  const ExrPlan p = planExr(in->header());
  if (!p.covered) return nullptr;
  const bool toFloat = space == ColorSpaceRequest::Srgb;  // encoded half/float data: decoded once into float
  const uint64_t raw = uint64_t(p.width) * uint64_t(p.height) * uint64_t(p.channels) * texelBytes(p.format);
  const uint64_t held = textureBytesWithMips(p.width, p.height, p.channels, toFloat ? TexelFormat::Float : p.format);
  const std::string what = textureChargeLabel(label, p.width, p.height, p.channels);
  context.checkTransient(saturatingAdd(held, toFloat ? raw : 0), what, where);  // before the pixels are allocated
  std::vector<uint8_t> texels(raw);
  std::vector<std::string> names;
  for (const ExrChannel& c : p.kept) names.push_back(c.name);
  if (!readChannels(bytes, *in, names, p.format == TexelFormat::Half ? Imf::HALF : Imf::FLOAT, texels.data())) return nullptr;
  context.charge(held, what, where);
  auto image = toFloat ? linearFloatCopy(label, p.width, p.height, p.channels, p.format, std::move(texels))
                       : std::make_shared<TextureImage>(label, p.width, p.height, p.channels, p.format, ColorSpace::Linear, std::move(texels));
  image->setDeclaredLayout(declaredLayout(in->header()));
  return image;
}

std::optional<FloatPixels> readExrRgbDirectly(const std::vector<unsigned char>& bytes, const std::string& channel,
                                              const std::function<void(int width, int height)>& beforeAllocation) {
  if (!isExr(bytes)) return std::nullopt;
  MemoryStream stream(bytes);
  const std::unique_ptr<Imf::InputFile> in = openExr(stream);
  if (!in) return std::nullopt;
  const auto [width, height] = windowSize(in->header());
  const std::vector<ExrChannel> all = channelsInOrder(in->header());
  if (isDeep(in->header()) || width == 0 || all.empty()) return std::nullopt;
  std::vector<std::string> names;
  for (const ExrChannel& c : all) {
    if (c.type == Imf::UINT) return std::nullopt;  // integer data: the module decides its encoding
    if (channel.empty() ? names.size() < 3 : c.name == channel) names.push_back(c.name);
  }
  if (names.size() != (channel.empty() ? 3u : 1u)) return std::nullopt;  // the module lists what there is
  beforeAllocation(width, height);
  FloatPixels px{width, height, std::vector<float>(size_t(width) * size_t(height) * names.size())};
  if (!readChannels(bytes, *in, names, Imf::FLOAT, px.values.data())) return std::nullopt;
  if (names.size() == 1) {  // one channel as grey in R, G and B
    std::vector<float> grey(px.values.size() * 3);
    for (size_t i = 0; i < px.values.size(); ++i) grey[3 * i] = grey[3 * i + 1] = grey[3 * i + 2] = px.values[i];
    px.values = std::move(grey);
  }
  return px;
}

}  // namespace glint
