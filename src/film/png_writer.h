// 8-bit RGB PNG files (the preview, `-o x.png`, the compare heatmaps) written by Glint itself with
// zlib: no OpenImageIO to load (0.5 s at every start, core/image_module.h), and the rows filtered
// and deflated in parallel strips. Each strip is its own raw deflate stream, sync-flushed so that
// the streams join into one (pigz's method), with the Adler-32s combined; each row gets the PNG
// filter with the smallest sum of absolute differences, as libpng's heuristic chooses. A PNG
// decoder reads the same pixels whichever filters and strips were chosen.
#pragma once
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

}  // namespace glint
