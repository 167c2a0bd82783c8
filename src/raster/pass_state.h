// What a raster pass draws and with which fixed-function state. Each pass owns its state, so
// later passes (depth-only shadow maps, stencil volumes, blended passes) add state here rather
// than special cases in the rasterizer.
#pragma once
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "raster/fixed_point.h"
#include "scene/alpha_mask.h"
#include "scene/scene.h"

namespace glint {

// Reversed-Z: depth 1 at the near plane, 0 at the far plane, so nearer means greater.
enum class DepthTest { Always, Greater };

// OpenGL's stencil operations; Increment/Decrement wrap (INCR_WRAP, DECR_WRAP) modulo 2^bits.
enum class StencilOp { Keep, Zero, Replace, Increment, Decrement };
enum class StencilTest { Always, Equal, NotEqual };

// Stencil state with separate operations for front and back faces (GL 2.0's
// glStencilOpSeparate): sfail when the stencil test fails, zfail when it passes but the depth test
// fails, zpass when both pass.
struct StencilFaceOps {
  StencilOp sfail = StencilOp::Keep, zfail = StencilOp::Keep, zpass = StencilOp::Keep;
};
struct StencilState {
  bool enabled = false;
  StencilTest test = StencilTest::Always;
  uint32_t ref = 0;
  int bits = 8;
  StencilFaceOps front, back;
};

struct PassState {
  DepthTest depthTest = DepthTest::Greater;
  bool depthWrite = true;
  bool cullBackFaces = true;  // per draw, a two-sided material turns culling off
  // false: no far-plane clipping (what ARB_depth_clamp is used for), so that geometry at infinity
  // (shadow volumes' far caps, w = 0) rasterizes instead of being clipped away. Depths beyond the
  // far plane are not clamped to it, as GL would: they stay slightly below 0 (reversed-Z), so they
  // still order correctly and a volume's depth plane is not bent by a clamped vertex.
  bool farClip = true;
  StencilState stencil;
};

// One mesh drawn with one transform. `instance` indexes Scene::instances.
struct DrawItem {
  const Mesh* mesh = nullptr;
  Mat4 clipFromObject{1.0f};
  uint32_t instance = 0;
  bool twoSided = false;
  bool mirrored = false;  // the transform reverses winding (glTF: negative determinant)
  // Homogeneous w per vertex (null: every w is 1). Shadow volumes put extruded vertices at
  // infinity with w = 0; positions are then directions.
  const float* vertexW = nullptr;
  // An alpha-masked material: fragments where its alpha is below the cutoff are discarded before
  // the depth test (scene/alpha_mask.h). Null: opaque.
  const AlphaMask* alphaMask = nullptr;
};

struct Viewport {
  int width = 0, height = 0;
  // The range of the pass's sample offsets inside a pixel (1/256 pixel from its corner, both axes):
  // binning files a triangle in the tiles of every pixel one of whose samples its box may hold.
  // The centre for single-sample passes.
  int32_t sampleMin = 128, sampleMax = 128;
};

// Screen tiles: the unit of parallel work and of binning.
struct TileGrid {
  static constexpr int kTileSize = 64;
  int width = 0, height = 0;  // in pixels
  int tilesX = 0, tilesY = 0;
  TileGrid() = default;
  TileGrid(int w, int h) : width(w), height(h), tilesX((w + kTileSize - 1) / kTileSize), tilesY((h + kTileSize - 1) / kTileSize) {}
  int count() const { return tilesX * tilesY; }
};

}  // namespace glint
