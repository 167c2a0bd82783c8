// The film's storage precision, on its own so that render options can name it.
#pragma once
#include <cstdint>

namespace glint {

// How the film keeps colour and coverage. Float: 16 bytes a pixel (RGB and A). Half: each sample
// already as a half EXR stores it (film/half_samples.h: clamped to ±65504, NaN and Inf as 0,
// rounded to nearest even), 8 bytes a pixel: for a render whose one output is a half EXR, the
// same file from half the memory — a fresh process's first touches of the film, which the kernel
// zeroes page by page, were most of what a fresh frame paid over a warm one (docs/PERFORMANCE.md).
enum class FilmPrecision : uint8_t { Float, Half };

}  // namespace glint
