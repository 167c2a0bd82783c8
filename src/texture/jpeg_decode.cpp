// JPEG textures with libjpeg, as OpenImageIO 2.4's reader decodes them (texture/direct_decode.h):
// libjpeg's default decompression (islow DCT, fancy upsampling), RGB or grey, sRGB (the module
// reads no Exif: jpegWithoutMetadata drops it before either decoder sees the file).
#include <cstdio>  // jpeglib.h needs FILE

#include <jpeglib.h>

#include <csetjmp>
#include <vector>

#include "texture/direct_decode.h"
#include "texture/image_checks.h"

namespace glint {

namespace {

struct JpegErrors {
  jpeg_error_mgr pub;  // first: libjpeg's callbacks get a pointer to it
  std::jmp_buf jump;
  bool warned;
};

void fail(j_common_ptr cinfo) { std::longjmp(reinterpret_cast<JpegErrors*>(cinfo->err)->jump, 1); }
// libjpeg's first warning (corrupt data, a premature end) is what OpenImageIO records as an error
// and the module fails on: such a file goes to the module, which says so.
void warn(j_common_ptr cinfo, int level) {
  if (level < 0) reinterpret_cast<JpegErrors*>(cinfo->err)->warned = true;
}

struct JpegReader {
  jpeg_decompress_struct cinfo{};
  JpegErrors errors{};
  bool created = false;
  ~JpegReader() {
    if (created) jpeg_destroy_decompress(&cinfo);
  }
};

struct JpegPlan {
  bool covered = false;
  int width = 0, height = 0, channels = 0;
};

// The libjpeg calls that may fail, each in a frame of its own that the error handler's longjmp
// returns to: nothing in these frames has a destructor, or changes after setjmp and is read after.
bool readHeader(JpegReader* r, const std::vector<unsigned char>* bytes, JpegPlan* plan) {
  r->cinfo.err = jpeg_std_error(&r->errors.pub);
  r->errors.pub.error_exit = fail;
  r->errors.pub.emit_message = warn;
  if (setjmp(r->errors.jump)) return false;
  jpeg_create_decompress(&r->cinfo);
  r->created = true;
  jpeg_mem_src(&r->cinfo, bytes->data(), static_cast<unsigned long>(bytes->size()));
  if (jpeg_read_header(&r->cinfo, FALSE) != JPEG_HEADER_OK) return false;
  // CMYK and YCCK: OpenImageIO converts them to RGB itself (not reproduced).
  if (r->cinfo.jpeg_color_space == JCS_CMYK || r->cinfo.jpeg_color_space == JCS_YCCK) return true;
  // The output size without starting the decompression: a progressive file's start reads every
  // scan into whole-image coefficient buffers, which are allocated only when the decode runs.
  jpeg_calc_output_dimensions(&r->cinfo);
  plan->width = int(r->cinfo.output_width);
  plan->height = int(r->cinfo.output_height);
  plan->channels = r->cinfo.output_components;
  // OpenImageIO's channel count is the file's component count.
  plan->covered = !r->errors.warned && r->cinfo.num_components == plan->channels && (plan->channels == 1 || plan->channels == 3) &&
                  plan->width >= 1 && plan->height >= 1 && plan->width <= kMaxTextureSide && plan->height <= kMaxTextureSide &&
                  uint64_t(plan->width) * uint64_t(plan->height) * uint64_t(plan->channels) <= kMaxTextureBytes;
  return true;
}

bool readRows(JpegReader* r, unsigned char* texels, const JpegPlan* p) {
  if (setjmp(r->errors.jump)) return false;
  (void)jpeg_start_decompress(&r->cinfo);
  if (int(r->cinfo.output_width) != p->width || int(r->cinfo.output_height) != p->height || r->cinfo.output_components != p->channels)
    return false;  // not what the header promised: the texels are sized for that
  const size_t rowBytes = size_t(p->width) * size_t(p->channels);
  while (r->cinfo.output_scanline < r->cinfo.output_height) {
    JSAMPROW row = texels + size_t(r->cinfo.output_scanline) * rowBytes;
    if (jpeg_read_scanlines(&r->cinfo, &row, 1) != 1) return false;
  }
  return !r->errors.warned;
}

}  // namespace

std::optional<PendingDecode> beginJpegDecode(const std::vector<unsigned char>& bytes, const std::string& label, ColorSpaceRequest space,
                                            bool asColor, const SourceLocation& where, const LoadContext& context) {
  if (!isJpeg(bytes)) return std::nullopt;
  // libjpeg's state lives as long as the decode that finishes it (and so do the bytes: the caller's).
  struct State {
    JpegReader r;
    JpegPlan p;
  };
  auto st = std::make_shared<State>();
  // A libjpeg failure or warning gives nothing: the module decodes the file again and says why.
  if (!readHeader(&st->r, &bytes, &st->p) || !st->p.covered) return std::nullopt;
  const JpegPlan& p = st->p;
  const uint64_t held = textureBytesWithMips(p.width, p.height, p.channels, TexelFormat::U8);
  context.charge(held, textureChargeLabel(label, p.width, p.height, p.channels), where);  // before the pixels are allocated
  const ColorSpace colorSpace = eightBitColorSpace(space, asColor, false);
  return PendingDecode{held, [st, label, colorSpace]() -> std::shared_ptr<const TextureImage> {
                         const JpegPlan& p = st->p;
                         std::vector<uint8_t> texels(size_t(p.width) * size_t(p.height) * size_t(p.channels));
                         if (!readRows(&st->r, texels.data(), &p)) return nullptr;
                         return std::make_shared<TextureImage>(label, p.width, p.height, p.channels, TexelFormat::U8, colorSpace, std::move(texels));
                       }};
}

}  // namespace glint
