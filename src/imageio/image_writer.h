// The image module's OpenImageIO writer (PNG, JPEG, TIFF, HDR; and the merge's EXR), for the
// module's own files: an OpenImageIO writer on an OutputFile (core/output_file), fed strip by strip.
#pragma once
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <functional>
#include <memory>
#include <string>

#include "core/output_file.h"

namespace glint {

// Rows converted and handed to OpenImageIO per call (a multiple of EXR's 16-row zip blocks).
constexpr int kImageStripRows = 256;

// The OutputFile as an OpenImageIO I/O proxy: positioned writes, each checked by the OutputFile,
// which keeps the first failure (OpenImageIO's writers do not all check what a proxy returns).
struct FileProxy final : OIIO::Filesystem::IOProxy {
  OutputFile& file;
  explicit FileProxy(OutputFile& f) : IOProxy(f.target(), Write), file(f) {}
  const char* proxytype() const override { return "glint-output"; }
  void close() override {}  // writeFileAtomically closes the descriptor and checks that close
  size_t write(const void* buf, size_t size) override {
    const size_t n = file.writeAt(buf, size, m_pos);
    m_pos += int64_t(n);
    return n;
  }
  size_t pwrite(const void* buf, size_t size, int64_t offset) override { return file.writeAt(buf, size, offset); }
  size_t read(void* buf, size_t size) override {
    const size_t n = file.readAt(buf, size, m_pos);
    m_pos += int64_t(n);
    return n;
  }
  size_t pread(void* buf, size_t size, int64_t offset) override { return file.readAt(buf, size, offset); }
  size_t size() const override { return size_t(file.size()); }
};

// An OpenImageIO writer opened on `file` (through its proxy where the format supports one; the
// writer is declared last, so it is closed before the proxy goes), and what a failed write on it
// means (the file's errno where it has one). Throws RenderError.
struct ImageWriter {
  std::unique_ptr<FileProxy> proxy;
  std::unique_ptr<OIIO::ImageOutput> out;
};
ImageWriter openImageWriter(OutputFile& file, const OIIO::ImageSpec& spec);
std::string writeFailure(OutputFile& file, OIIO::ImageOutput& out);

// Writes `path` atomically: `convert(y, row)` fills row y with spec.nchannels floats.
void writeOiioImage(const std::string& path, const OIIO::ImageSpec& spec, const std::function<void(int y, float* row)>& convert);

}  // namespace glint
