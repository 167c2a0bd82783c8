// 8-bit RGB PNG files (the preview, `-o x.png`, the compare heatmaps) written by Glint itself with
// zlib: no OpenImageIO to load (0.5 s at every start, core/image_module.h), and the rows filtered
// and deflated in parallel strips. Each strip is its own raw deflate stream, sync-flushed so that
// the streams join into one (pigz's method), with the Adler-32s combined; each row gets the PNG
// filter with the smallest sum of absolute differences, as libpng's heuristic chooses. A PNG
// decoder reads the same pixels whichever filters and strips were chosen.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace glint {

// Writes `path` atomically (core/output_file): `row(y, rgb)` fills row y with 3 × width bytes.
// The file says it is sRGB (sRGB, gAMA and cHRM chunks, as libpng writes them) and carries `text`
// as tEXt chunks. Throws RenderError naming `path`.
void writePngRgb8(const std::string& path, int width, int height, const std::vector<std::pair<std::string, std::string>>& text,
                  const std::function<void(int y, unsigned char* rgb)>& row);

// Row `cur` of n bytes (`prev` the row above it, zeros above the first) as PNG stores it, into
// out: the filter type, then the n filtered bytes. The filter is the one of the five whose bytes,
// read as signed, sum smallest in magnitude (libpng's heuristic), the first of equals.
void filterPngRow(const unsigned char* cur, const unsigned char* prev, size_t n, unsigned char* out);
// The heuristic's five sums: sums[f] adds up filter f's bytes of that row, read as signed, in
// magnitude.
void pngFilterSums(const unsigned char* cur, const unsigned char* prev, size_t n, uint32_t (&sums)[5]);

}  // namespace glint
