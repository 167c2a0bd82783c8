// The image data of a plain PNG (8 bits per channel; grey, grey and alpha, RGB or RGBA; no tRNS
// chunk; not interlaced), inflated by Intel ISA-L and unfiltered here: the rows libpng's
// png_read_image gives for such a file, 3–5 × faster. Why: zlib's inflate and libpng's filters
// were most of a glTF asset's load, 57–72 ms per 2048² texture against ISA-L's 6–13 ms inflate
// (docs/PERFORMANCE.md). Only for a clean file: anything else (a CRC or the Adler-32 that does not
// match, IDAT chunks apart, a zlib header zlib refuses, a stream that ends before the image or goes
// on past it, an unknown filter type) makes it return false, and the caller decodes the file with
// libpng, whose warnings and errors then apply as they always did.
#pragma once
#include <cstddef>
#include <cstdint>

namespace glint {

// `file` (size bytes) is a whole PNG whose header libpng has read and found plain, `channels`
// its samples per pixel (1–4). Writes height rows of width · channels bytes into `rows`.
bool readPlainPngRows(const unsigned char* file, size_t size, int width, int height, int channels, uint8_t* rows);

}  // namespace glint
