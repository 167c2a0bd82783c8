#include "test_helpers.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include <Imath/half.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>

#include "film/exr_writer.h"

namespace fs = std::filesystem;

namespace glint::test {

std::string outputPath(const std::string& name) {
  fs::create_directories(GLINT_TEST_OUTPUT_DIR);
  return std::string(GLINT_TEST_OUTPUT_DIR) + "/" + name;
}

std::string copyToOutput(const std::string& rel, const std::string& dir) {
  namespace fs = std::filesystem;
  const fs::path folder = outputPath(dir);
  fs::create_directories(folder);
  const fs::path copy = folder / fs::path(rel).filename();
  fs::copy_file(sourcePath(rel), copy, fs::copy_options::overwrite_existing);
  return copy.string();
}

std::vector<std::string> sceneFiles() {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(sourcePath("scenes")))
    if (e.path().extension() == ".json") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

Scene sceneFromText(const std::string& json, const std::vector<std::string>& defines) {
  JsonSource doc = JsonSource::parse(json, "<test>");
  ParseOptions opts;
  for (const auto& d : defines) opts.overrides.push_back(parseOverride(d));
  return parseScene(doc, sourcePath("scenes"), opts);
}

GlintRun runGlint(const std::vector<std::string>& args, const GlintLimits& limits, const std::function<void()>& beforeExec) {
  int pipeFds[2];
  GlintRun r;
  if (pipe(pipeFds) != 0) return r;
  const pid_t pid = fork();
  if (pid < 0) return r;
  if (pid == 0) {
    dup2(pipeFds[1], 1);
    dup2(pipeFds[1], 2);
    close(pipeFds[0]);
    close(pipeFds[1]);
#ifndef GLINT_SANITIZED
    if (limits.addressSpace) {
      rlimit l{rlim_t(limits.addressSpace), rlim_t(limits.addressSpace)};
      setrlimit(RLIMIT_AS, &l);
    }
#endif
    if (limits.fileSize) {
      signal(SIGXFSZ, SIG_IGN);  // stays ignored across exec: writes fail with EFBIG instead
      rlimit l{rlim_t(limits.fileSize), rlim_t(limits.fileSize)};
      setrlimit(RLIMIT_FSIZE, &l);
    }
    if (beforeExec) beforeExec();
    std::vector<char*> argv{const_cast<char*>(GLINT_EXE)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(GLINT_EXE, argv.data());
    _exit(127);
  }
  close(pipeFds[1]);
  fcntl(pipeFds[0], F_SETFL, O_NONBLOCK);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(limits.timeoutSeconds);
  int status = 0;
  for (;;) {
    char buf[4096];
    ssize_t n;
    while ((n = read(pipeFds[0], buf, sizeof buf)) > 0) r.output.append(buf, size_t(n));
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      r.timedOut = true;
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    usleep(2000);
  }
  char buf[4096];
  ssize_t n;
  while ((n = read(pipeFds[0], buf, sizeof buf)) > 0) r.output.append(buf, size_t(n));
  close(pipeFds[0]);
  if (WIFEXITED(status)) r.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  return r;
}

RenderResult renderText(const std::string& json, int threads) {
  Scene s = sceneFromText(json);
  RenderOptions o;
  o.threads = threads;
  return renderScene(s, o);
}

Image readExrRgb(const std::string& path) {
  OIIO::ImageBuf buf(path);
  Image img;
  if (!buf.read(0, 0, true, OIIO::TypeDesc::FLOAT)) return img;
  const auto& spec = buf.spec();
  img.width = spec.width;
  img.height = spec.height;
  img.rgb.resize(size_t(img.width) * img.height * 3);
  buf.get_pixels(OIIO::ROI(0, img.width, 0, img.height, 0, 1, 0, 3), OIIO::TypeDesc::FLOAT, img.rgb.data());
  return img;
}

Image filmImage(const Film& film, bool quantizeToHalf) {
  Image img;
  img.width = film.width;
  img.height = film.height;
  img.rgb.resize(film.color.size() * 3);
  for (size_t i = 0; i < film.color.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      float v = std::clamp(film.color[i][c], -65504.0f, 65504.0f);
      img.rgb[3 * i + c] = quantizeToHalf ? static_cast<float>(Imath::half(v)) : film.color[i][c];
    }
  return img;
}

ImageDiff compareImages(const Image& a, const Image& b, double pixelThreshold) {
  ImageDiff d;
  if (a.width != b.width || a.height != b.height) { d.meanAbs = d.maxAbs = d.fractionAbove = 1e30; return d; }
  size_t n = size_t(a.width) * a.height, above = 0;
  double sum = 0.0;
  for (size_t i = 0; i < n; ++i) {
    double worst = 0.0;
    for (int c = 0; c < 3; ++c) {
      double e = std::abs(double(a.rgb[3 * i + c]) - b.rgb[3 * i + c]);
      if (!std::isfinite(e)) e = 1e30;
      sum += e;
      worst = std::max(worst, e);
    }
    d.maxAbs = std::max(d.maxAbs, worst);
    if (worst > pixelThreshold) ++above;
  }
  d.meanAbs = sum / (3.0 * std::max<size_t>(n, 1));
  d.fractionAbove = double(above) / std::max<size_t>(n, 1);
  return d;
}

void writeFailureImages(const std::string& stem, const Image& actual, const Image& reference) {
  auto write = [](const std::string& path, const Image& img) {
    OIIO::ImageSpec spec(img.width, img.height, 3, OIIO::TypeDesc::FLOAT);
    auto out = OIIO::ImageOutput::create(path);
    if (out && out->open(path, spec)) { out->write_image(OIIO::TypeDesc::FLOAT, img.rgb.data()); out->close(); }
  };
  write(outputPath(stem + ".actual.exr"), actual);
  if (reference.width > 0) write(outputPath(stem + ".reference.exr"), reference);
  if (reference.width == actual.width && reference.height == actual.height) {
    Image diff = actual;
    for (size_t i = 0; i < diff.rgb.size(); ++i) diff.rgb[i] = 10.0f * std::abs(actual.rgb[i] - reference.rgb[i]);
    write(outputPath(stem + ".diff.exr"), diff);
  }
}

}  // namespace glint::test
