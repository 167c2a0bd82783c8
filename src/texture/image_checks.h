// Checks on encoded image bytes made before a decoder sees them, for what the decoders handle
// badly: libjpeg fills a truncated JPEG's missing rows with grey and only warns (a 1.3 KB file
// declaring 65500² then "decodes" to gigabytes of grey), and libpng prints its own "libpng error"
// line to stderr before OpenImageIO reports the same failure. The checks walk the container
// (JPEG markers and segment lengths; PNG chunks with their CRCs) and say what is wrong.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace glint {

// The signatures the decoders are chosen by, whatever a file's name says: JPEG's SOI marker
// (FF D8) and PNG's eight bytes.
bool isJpeg(const std::vector<unsigned char>& bytes);
bool isPng(const std::vector<unsigned char>& bytes);
// OpenEXR's magic number (76 2F 31 01), and a Radiance file's program type ("#?RADIANCE" or
// "#?RGBE", the two that Radiance and the RGBE code write).
bool isExr(const std::vector<unsigned char>& bytes);
bool isExr(const unsigned char* bytes, size_t size);
bool isRadiance(const std::vector<unsigned char>& bytes);

// For JPEG bytes: "" when the markers and segments run whole to the end-of-image marker after the
// last scan, and the scans hold enough data for the size the frame header declares; otherwise
// what is wrong. Bytes that are not a JPEG give "".
std::string jpegStructureProblem(const std::vector<unsigned char>& bytes);

// The JPEG without its metadata segments — APP1 (Exif, XMP), APP12 and APP13 (Photoshop, IPTC) —
// which Glint reads nothing from and whose parsers in OpenImageIO trust their lengths (a fuzzed
// APP13 overflowed the heap in OIIO 2.4's decode_iptc_iim). The image data, JFIF (APP0), the ICC
// profile (APP2) and Adobe's colour transform (APP14) stay. The segments are found as libjpeg
// finds them (fill bytes, stray bytes, markers without a length). Bytes that are not a JPEG are
// returned unchanged; from a segment that does not parse on (libjpeg stops there with an error),
// the bytes are copied unchanged.
std::vector<unsigned char> jpegWithoutMetadata(const std::vector<unsigned char>& bytes);

// For PNG bytes: "" when every chunk is whole, its CRC right and IEND present; otherwise what is
// wrong. Bytes that are not a PNG give "" (the decoder decides what they are).
std::string pngStructureProblem(const std::vector<unsigned char>& bytes);

// For OpenEXR bytes: "" when every attribute of every header (name, type name, size, value) lies
// within the file, `fileSize` bytes long, of which `head` is the start; otherwise what does not
// ("attribute \"x\" declares 1.9e9 bytes, 803 remain"), or that the headers run past `head`
// when the file is longer. Bytes that are not an EXR give "". Why: OpenEXR 3.1's C++ reader
// (Glint's direct decoder, and OpenImageIO's in the image module) resizes a string attribute to
// the size the file declares before reading it, so an 852-byte file declaring a 1.9 GB attribute
// took that much memory whatever --max-memory said (found by fuzz_image, stop 44).
std::string exrStructureProblem(const unsigned char* head, size_t headSize, uint64_t fileSize);
std::string exrStructureProblem(const std::vector<unsigned char>& bytes);

// "" if `have` bytes hold the `need` a header declaring width × height asks for, otherwise the
// sentence every "too short for its size" check gives: what the header declares, the bytes of
// `data` ("pixel data", "image data") there are and the least needed.
std::string tooFewBytes(uint64_t width, uint64_t height, const char* data, uint64_t have, uint64_t need);

// For bytes the image module decodes (no direct decoder): "" unless they are a binary PNM (P4,
// P5, P6), a BMP whose rows are not compressed (BI_RGB, bit fields; either header), or — for a
// name ending .tga — a TGA, and hold fewer bytes of pixel data than the size their header declares
// needs; then what is wrong ("not a valid BMP image: …"). OpenImageIO's readers allocate the whole image before they find the
// data short: a 154-byte BMP declaring 16000² took 0.9 GB and 1.7 s to be refused. The bounds are
// what the readers read: PNM rows of ⌈w·bits/8⌉ bytes; BMP rows padded to 4 bytes, the last one
// whole or not; TGA texels of ⌈depth/8⌉ bytes, or for run-length data one packet (its byte and one
// texel) per 128 texels.
std::string uncompressedImageProblem(const std::vector<unsigned char>& bytes, const std::string& extension);

// OpenImageIO's error text condensed to one line: repeated lines (libpng's and the reader's own
// wording of one failure) and the generic "PNG library error" are dropped, the rest joined by "; ".
std::string condenseImageError(const std::string& text);

}  // namespace glint
