// ZIP-compressed and uncompressed EXR files written chunk by chunk: OpenEXRCore writes the header
// and the chunk table, Glint packs and compresses the chunks itself, all of a strip's chunks in
// parallel, with libdeflate (OpenEXR's zip is zlib's deflate: 2.0× slower at its level 4 on a 4K
// frame, for a file 1 % larger; docs/PERFORMANCE.md, "The render a user runs"). The bytes each chunk holds are
// OpenEXR's own format (channels in name order, line by line; zip's byte split and delta
// predictor), so every EXR reader decodes the same pixels.
#pragma once
#include <cstdint>
#include <functional>
#include <string>

#include "core/output_file.h"
#include "film/exr_writer.h"

namespace glint {

// Writes spec's image into `file` (compression Zip or None), from `lineChannels` if it is given,
// else from `convert`'s interleaved rows. Throws RenderError.
void writeExrChunks(OutputFile& file, const ImageFileSpec& spec, const std::function<void(int y, float* row)>& convert,
                    const LineChannelsFn& lineChannels = {});

// Now as OpenImageIO's DateTime ("YYYY:MM:DD HH:MM:SS", local time), which it reads from capDate.
std::string exrCaptureDate();

}  // namespace glint
