#include "film/igzip_level1.h"

#include <isa-l/igzip_lib.h>

#include <algorithm>

namespace glint {

IgzipLevel1::IgzipLevel1() : stream_(std::make_unique<isal_zstream>()), levelBuffer_(ISAL_DEF_LVL1_DEFAULT) {}
IgzipLevel1::~IgzipLevel1() = default;
IgzipLevel1::IgzipLevel1(IgzipLevel1&&) noexcept = default;
IgzipLevel1& IgzipLevel1::operator=(IgzipLevel1&&) noexcept = default;

// A fresh stream at level 1 over this object's hash tables (each call is a stream of its own).
void IgzipLevel1::start(bool stateless) {
  isal_zstream& s = *stream_;
  if (stateless) isal_deflate_stateless_init(&s);
  else isal_deflate_init(&s);
  s.level = 1;
  s.level_buf = levelBuffer_.data();
  s.level_buf_size = uint32_t(levelBuffer_.size());
}

size_t IgzipLevel1::zlibStream(const uint8_t* in, size_t n, uint8_t* out, size_t capacity) {
  if (n > UINT32_MAX) return 0;  // a chunk that large (thousands of channels) is stored raw by the caller
  start(true);
  isal_zstream& s = *stream_;
  s.gzip_flag = IGZIP_ZLIB;
  s.end_of_stream = 1;
  s.next_in = const_cast<uint8_t*>(in);  // igzip does not write its input
  s.avail_in = uint32_t(n);
  s.next_out = out;
  s.avail_out = uint32_t(std::min<size_t>(capacity, UINT32_MAX));
  return isal_deflate_stateless(&s) == COMP_OK ? size_t(s.total_out) : 0;  // STATELESS_OVERFLOW: does not fit
}

size_t IgzipLevel1::rawStream(const uint8_t* in, size_t n, bool last, uint8_t* out, size_t capacity) {
  if (n > UINT32_MAX) return 0;
  start(false);
  isal_zstream& s = *stream_;
  s.gzip_flag = IGZIP_DEFLATE;
  s.flush = last ? NO_FLUSH : SYNC_FLUSH;
  s.end_of_stream = last ? 1 : 0;
  s.next_in = const_cast<uint8_t*>(in);  // igzip does not write its input
  s.avail_in = uint32_t(n);
  s.next_out = out;
  s.avail_out = uint32_t(std::min<size_t>(capacity, UINT32_MAX));
  const int rv = isal_deflate(&s);
  // Done: every byte taken, with room left over (so the flush's empty stored block was written,
  // igzip's own rule), and for the last stream the final block ended.
  const bool done = rv == COMP_OK && s.avail_in == 0 && s.avail_out > 0 && (!last || s.internal_state.state == ZSTATE_END);
  return done ? size_t(s.total_out) : 0;
}

}  // namespace glint
