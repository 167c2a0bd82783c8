// What the llvmpipe benchmarks share: an OSMesa core-profile 3.3 context, a float RGBA colour
// target (with an optional 32-bit float depth buffer) bound as the framebuffer, and a shader
// program from GLSL sources. Every failure exits: these are benchmarks, not library code.
#pragma once
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <cstdio>
#include <cstdlib>
#include <vector>

namespace glint::bench {

struct OsmesaTarget {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> dummy;  // OSMesa's own buffer, unused: drawing goes to the FBO
  GLuint drawFbo = 0, resolveFbo = 0;  // multisampled: drawn into drawFbo, blitted to resolveFbo
};

// A core-profile 3.3 context current on OSMesa's own w × h buffer (drawing goes to an FBO).
inline OsmesaTarget makeContext(int w, int h) {
  OsmesaTarget t;
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  t.context = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!t.context) { std::fprintf(stderr, "OSMesaCreateContextAttribs failed\n"); std::exit(1); }
  t.dummy.resize(size_t(w) * h * 4);
  OSMesaMakeCurrent(t.context, t.dummy.data(), GL_UNSIGNED_BYTE, w, h);
  return t;
}

// Multisampled (samples > 1): RGBA32F and DEPTH32F multisample renderbuffers, drawn into, and
// a single-sample float texture the frame is resolved into by glBlitFramebuffer (a box resolve).
// `resolve` blits and leaves the resolved frame bound for reading.
inline OsmesaTarget makeMultisampleTarget(int w, int h, int samples) {
  OsmesaTarget t = makeContext(w, h);
  GLuint colorRb, depthRb, colorTex;
  glGenFramebuffers(1, &t.drawFbo);
  glBindFramebuffer(GL_FRAMEBUFFER, t.drawFbo);
  glGenRenderbuffers(1, &colorRb);
  glBindRenderbuffer(GL_RENDERBUFFER, colorRb);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA32F, w, h);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colorRb);
  glGenRenderbuffers(1, &depthRb);
  glBindRenderbuffer(GL_RENDERBUFFER, depthRb);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT32F, w, h);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depthRb);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) { std::fprintf(stderr, "multisample FBO incomplete\n"); std::exit(1); }
  GLint got = 0;
  glGetIntegerv(GL_SAMPLES, &got);
  if (got != samples) { std::fprintf(stderr, "llvmpipe gave %d samples for %d\n", got, samples); std::exit(1); }
  glGenFramebuffers(1, &t.resolveFbo);
  glBindFramebuffer(GL_FRAMEBUFFER, t.resolveFbo);
  glGenTextures(1, &colorTex);
  glBindTexture(GL_TEXTURE_2D, colorTex);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, nullptr);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, colorTex, 0);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) { std::fprintf(stderr, "resolve FBO incomplete\n"); std::exit(1); }
  glBindFramebuffer(GL_FRAMEBUFFER, t.drawFbo);
  return t;
}

inline void resolveMultisample(const OsmesaTarget& t, int w, int h) {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, t.drawFbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, t.resolveFbo);
  glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, t.resolveFbo);
}

inline OsmesaTarget makeFloatTarget(int w, int h, bool depth) {
  OsmesaTarget t = makeContext(w, h);
  GLuint fbo, colorTex;
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glGenTextures(1, &colorTex);
  glBindTexture(GL_TEXTURE_2D, colorTex);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, nullptr);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, colorTex, 0);
  if (depth) {
    GLuint depthRb;
    glGenRenderbuffers(1, &depthRb);
    glBindRenderbuffer(GL_RENDERBUFFER, depthRb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depthRb);
  }
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) { std::fprintf(stderr, "FBO incomplete\n"); std::exit(1); }
  return t;
}

inline GLuint compileShader(GLenum type, const char* src) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) { char log[2048]; glGetShaderInfoLog(s, sizeof log, nullptr, log); std::fprintf(stderr, "shader: %s\n", log); std::exit(1); }
  return s;
}

// A linked program of the two shaders, in use.
inline GLuint useProgram(const char* vertex, const char* fragment) {
  GLuint prog = glCreateProgram();
  glAttachShader(prog, compileShader(GL_VERTEX_SHADER, vertex));
  glAttachShader(prog, compileShader(GL_FRAGMENT_SHADER, fragment));
  glLinkProgram(prog);
  glUseProgram(prog);
  return prog;
}

}  // namespace glint::bench
