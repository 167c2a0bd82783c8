// `glint merge` in the image module: tiles read and the frame written through OpenImageIO.
#include "film/exr_merge.h"

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <vector>

#include <unistd.h>

#include "core/diagnostics.h"
#include "core/input_file.h"
#include "core/output_file.h"
#include "film/exr_writer.h"
#include "imageio/image_writer.h"
#include "scene/scene_parser.h"
#include "texture/image_checks.h"

namespace glint {

namespace {

// Rows per strip written: a multiple of OpenEXR's 16-row zip blocks, fewer where rows are wide,
// so that a strip stays under kMaxStripBytes.
constexpr int kMergeStripRows = 64;
constexpr size_t kMaxStripBytes = size_t(256) << 20;
// Bytes per pixel: far beyond a film's channels (3 colours, 13 AOV channels, 2 ids, one visibility per light).
constexpr size_t kMaxPixelBytes = 4096;

// Attributes that say which render a tile belongs to: tiles that differ in one are not one frame.
constexpr const char* kSameRenderAttributes[] = {"glint:scene", "glint:overrides", "glint:version", "glint:techniques", "compression"};

struct OpenTile {
  InputFile file;  // the checked descriptor the reader reads through (/proc/self/fd/N)
  std::unique_ptr<OIIO::ImageInput> in;
  OIIO::ImageSpec spec;
};

OpenTile openTile(const std::string& path) {
  const SourceLocation where{path, 0, 0, ""};
  OpenTile t{InputFile::open(path, nullptr, where), nullptr, {}};
  // OpenEXR's magic number first: OpenImageIO tries every reader on a file the OpenEXR reader
  // refuses, and some (JPEG's Exif and IPTC parsers) trust what a hostile file says.
  // Then its headers against the file's size, before OpenEXR's reader allocates what an attribute
  // declares (texture/image_checks.h): a tile's headers are its first KBs, read up to 1 MiB.
  std::vector<unsigned char> head(size_t(std::min<uint64_t>(t.file.size(), uint64_t(1) << 20)));
  const ssize_t got = head.empty() ? 0 : ::pread(t.file.fd(), head.data(), head.size(), 0);
  head.resize(got > 0 ? size_t(got) : 0);
  if (!isExr(head))
    throw InputError(where, "expected an OpenEXR tile, found a file that does not begin with OpenEXR's magic number (76 2f 31 01)");
  if (const std::string problem = exrStructureProblem(head.data(), head.size(), t.file.size()); !problem.empty())
    throw InputError(where, "expected an OpenEXR tile, found a file whose header does not fit it: " + problem);
  t.in = OIIO::ImageInput::open(t.file.procPath());
  if (!t.in) {
    (void)OIIO::geterror();  // its message names the /proc path it was opened by, not the file
    throw InputError(where, "expected an OpenEXR tile, found a file OpenImageIO cannot read as an image");
  }
  if (std::string(t.in->format_name()) != "openexr") throw InputError(where, fmt::format("expected an OpenEXR tile, found {}", t.in->format_name()));
  t.spec = t.in->spec();
  const OIIO::ImageSpec& s = t.spec;
  if (s.depth > 1 || s.width <= 0 || s.height <= 0) throw InputError(where, "expected a 2-D image with pixels");
  // A frame Glint renders: a forged header cannot make the merge allocate without bound.
  if (s.full_width <= 0 || s.full_height <= 0 || s.full_width > kMaxFilmSide || s.full_height > kMaxFilmSide || s.pixel_bytes(true) > kMaxPixelBytes)
    throw InputError(where, fmt::format("expected a frame of at most {0}×{0} pixels of at most {1} bytes each, found {2}×{3} of {4}", kMaxFilmSide,
                                        kMaxPixelBytes, s.full_width, s.full_height, s.pixel_bytes(true)));
  return t;
}

std::string channelsOf(const OIIO::ImageSpec& s) {
  std::string out;
  for (int c = 0; c < s.nchannels; ++c) out += fmt::format("{}{}:{}", c ? " " : "", s.channelnames[size_t(c)], s.channelformat(c).c_str());
  return out;
}

// Every tile must be a window of the same render as the first.
void checkSameRender(const std::vector<OpenTile>& tiles, const std::vector<std::string>& paths) {
  const OIIO::ImageSpec& a = tiles[0].spec;
  for (size_t k = 1; k < tiles.size(); ++k) {
    const OIIO::ImageSpec& b = tiles[k].spec;
    auto refuse = [&](const std::string& what, const std::string& va, const std::string& vb) {
      throw InputError(fmt::format("{} and {} are not tiles of one render: their {} differ ({} against {})", paths[0], paths[k], what, printable(va),
                                   printable(vb)));
    };
    if (a.full_x != b.full_x || a.full_y != b.full_y || a.full_width != b.full_width || a.full_height != b.full_height)
      refuse("display windows", fmt::format("{}×{} at {},{}", a.full_width, a.full_height, a.full_x, a.full_y),
             fmt::format("{}×{} at {},{}", b.full_width, b.full_height, b.full_x, b.full_y));
    if (channelsOf(a) != channelsOf(b)) refuse("channels", channelsOf(a), channelsOf(b));
    for (const char* name : kSameRenderAttributes)
      if (a.get_string_attribute(name) != b.get_string_attribute(name)) refuse(name, a.get_string_attribute(name), b.get_string_attribute(name));
  }
}

// The tiles' data windows must cover the display window exactly once: inside it, pairwise
// disjoint, and of the frame's total area.
void checkTiling(const std::vector<OpenTile>& tiles, const std::vector<std::string>& paths) {
  const OIIO::ImageSpec& f = tiles[0].spec;
  uint64_t area = 0;
  for (size_t k = 0; k < tiles.size(); ++k) {
    const OIIO::ImageSpec& s = tiles[k].spec;
    if (s.x < f.full_x || s.y < f.full_y || s.x + s.width > f.full_x + f.full_width || s.y + s.height > f.full_y + f.full_height)
      throw InputError(fmt::format("{}: its pixels {},{} to {},{} leave the frame {}×{}", paths[k], s.x, s.y, s.x + s.width, s.y + s.height, f.full_width,
                                   f.full_height));
    for (size_t j = 0; j < k; ++j) {
      const OIIO::ImageSpec& o = tiles[j].spec;
      if (s.x < o.x + o.width && o.x < s.x + s.width && s.y < o.y + o.height && o.y < s.y + s.height)
        throw InputError(fmt::format("{} and {} overlap (pixels {},{} to {},{} and {},{} to {},{})", paths[j], paths[k], o.x, o.y, o.x + o.width,
                                     o.y + o.height, s.x, s.y, s.x + s.width, s.y + s.height));
    }
    area += uint64_t(s.width) * uint64_t(s.height);
  }
  const uint64_t frame = uint64_t(f.full_width) * uint64_t(f.full_height);
  if (area == frame) return;
  int row = f.full_y;  // the first row the tiles do not fill (they are disjoint: a short sum is a gap)
  for (; row < f.full_y + f.full_height; ++row) {
    int64_t covered = 0;
    for (const OpenTile& t : tiles)
      if (row >= t.spec.y && row < t.spec.y + t.spec.height) covered += t.spec.width;
    if (covered != f.full_width) break;
  }
  throw InputError(fmt::format("the {} tiles cover {} of the frame's {} pixels ({}×{}): {} are missing, the first in row {}", tiles.size(), area, frame,
                               f.full_width, f.full_height, frame - area, row));
}

// The merged file's spec: the first tile's, its data window the whole frame, glint:crop dropped
// and glint:renderSeconds the sum of the tiles'.
OIIO::ImageSpec mergedSpec(const std::vector<OpenTile>& tiles) {
  OIIO::ImageSpec spec = tiles[0].spec;
  spec.x = spec.full_x;
  spec.y = spec.full_y;
  spec.width = spec.full_width;
  spec.height = spec.full_height;
  spec.tile_width = spec.tile_height = spec.tile_depth = 0;
  spec.erase_attribute("glint:crop");
  float seconds = 0;
  for (const OpenTile& t : tiles) seconds += t.spec.get_float_attribute("glint:renderSeconds", 0.0f);
  if (spec.find_attribute("glint:renderSeconds")) spec.attribute("glint:renderSeconds", seconds);
  return spec;
}

// Rows [y0, y1) of the frame, gathered from every tile that holds some of them, in stored types.
void gatherStrip(std::vector<OpenTile>& tiles, const OIIO::ImageSpec& out, int y0, int y1, std::vector<unsigned char>& strip,
                 std::vector<unsigned char>& rows) {
  const size_t pixelBytes = out.pixel_bytes(true), rowBytes = pixelBytes * size_t(out.width);
  for (OpenTile& t : tiles) {
    const OIIO::ImageSpec& s = t.spec;
    const int a = std::max(y0, s.y), b = std::min(y1, s.y + s.height);
    if (a >= b) continue;
    const size_t tileRow = pixelBytes * size_t(s.width);
    rows.resize(tileRow * size_t(b - a));
    if (!t.in->read_scanlines(0, 0, a, b, 0, 0, s.nchannels, OIIO::TypeDesc::UNKNOWN, rows.data()))
      throw InputError(fmt::format("{}: cannot read rows {} to {}: {}", t.file.path(), a, b, t.in->geterror()));
    for (int y = a; y < b; ++y)
      std::memcpy(&strip[size_t(y - y0) * rowBytes + size_t(s.x - out.x) * pixelBytes], &rows[size_t(y - a) * tileRow], tileRow);
  }
}

void writeMerged(OutputFile& file, std::vector<OpenTile>& tiles, const OIIO::ImageSpec& spec) {
  const std::string& path = file.target();
  ImageWriter writer = openImageWriter(file, spec);
  auto& out = writer.out;
  auto why = [&] { return writeFailure(file, *out); };
  const size_t rowBytes = spec.pixel_bytes(true) * size_t(spec.width);
  const int stripRows = int(std::clamp<size_t>(kMaxStripBytes / rowBytes, 1, size_t(std::min(kMergeStripRows, spec.height))));
  std::vector<unsigned char> strip(rowBytes * size_t(stripRows)), rows;
  for (int y0 = spec.y; y0 < spec.y + spec.height; y0 += stripRows) {
    const int y1 = std::min(spec.y + spec.height, y0 + stripRows);
    gatherStrip(tiles, spec, y0, y1, strip, rows);
    if (!out->write_scanlines(y0, y1, 0, OIIO::TypeDesc::UNKNOWN, strip.data())) throw RenderError("cannot write " + path + ": " + why());
  }
  if (!out->close()) throw RenderError("cannot finish writing " + path + ": " + why());
}

}  // namespace

extern "C" decltype(mergeExrTiles) glint_imageio_merge_exr_tiles;

MergeSummary glint_imageio_merge_exr_tiles(const std::vector<std::string>& paths, const std::string& output) {
  if (paths.empty()) throw InputError("glint merge needs at least one tile");
  std::vector<OpenTile> tiles;
  std::vector<FileIdentity> inputs;
  for (const std::string& p : paths) {
    tiles.push_back(openTile(p));
    for (const FileIdentity& seen : inputs)
      if (seen.sameFile(tiles.back().file.identity())) throw InputError(fmt::format("{} and {} are the same file", seen.path, p));
    inputs.push_back(tiles.back().file.identity());
  }
  refuseOutputsOverInputs({{output, "the merged frame (-o)"}}, inputs);
  checkSameRender(tiles, paths);
  checkTiling(tiles, paths);
  const OIIO::ImageSpec spec = mergedSpec(tiles);
  writeFileAtomically(output, [&](OutputFile& file) { writeMerged(file, tiles, spec); });
  return {spec.width, spec.height, spec.nchannels, tiles.size()};
}

}  // namespace glint
