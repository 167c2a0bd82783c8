// How Glint's cost grows with the work (R6 goals 4 and 5): render time and peak memory against
// the triangle count (1 k … 10 M at 1920×1080) and against the pixel count (256² … 4096² at
// 100 k triangles), each fitted by least squares to  y = a + b·x  with R² reported, and every
// phase timed on its own (scene build as a stand-in for parse/load, plan, BVH, setup+bin,
// allocate, raster+shade, release of the frame's set-up storage; "other" is the rest of
// renderScene: the thread arena, the film's allocation). Each size renders fresh (no storage reused), as a user's render does,
// in a child process so that its peak RSS is its own.
//
//   scaling [--repeats N] [--threads T] [--traced]     (--traced: ray-traced shadows, so a BVH)
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "bench_scene.h"

using namespace glint;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// The llvmpipe benchmark's scene with about `triangles` triangles.
Scene scalingScene(long triangles, int width, int height, bool traced) {
  const int t = std::max(3, static_cast<int>(std::lround(std::sqrt(double(triangles)))));
  return litSphereScene(t, width, height, traced ? ShadowTechnique::RayTraced : ShadowTechnique::None);
}

struct Sample {
  double x = 0;                   // triangles or pixels
  double build = 0, total = 0;    // seconds: scene build; renderScene
  std::vector<std::pair<std::string, double>> phases;
  double peakBytes = 0;           // the child's peak RSS
};

// Runs one size in a child process (its own peak RSS), returning medians over `repeats`.
Sample measure(long triangles, int width, int height, bool traced, int threads, int repeats) {
  int fd[2];
  if (pipe(fd) != 0) std::exit(1);
  pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    double t0 = now();
    Scene scene = scalingScene(triangles, width, height, traced);
    const double build = now() - t0;
    // The run with the median total time, its phases with it (so that they add up).
    std::vector<std::pair<double, RenderStats>> runs;
    for (int r = 0; r < repeats; ++r) {
      RenderOptions o;
      o.threads = threads;
      const double s0 = now();
      RenderResult res = renderScene(scene, o);
      runs.emplace_back(now() - s0, res.stats);
    }
    std::sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    const auto& [medianTotal, last] = runs[runs.size() / 2];
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    std::string line = std::to_string(scene.triangleCount()) + " " + std::to_string(build) + " " + std::to_string(medianTotal) + " " +
                       std::to_string(double(ru.ru_maxrss) * 1024.0);
    for (const auto& [name, sec] : last.phaseSeconds) line += " " + name + "=" + std::to_string(sec);
    line += "\n";
    if (write(fd[1], line.data(), line.size()) < 0) _exit(1);
    _exit(0);
  }
  close(fd[1]);
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = read(fd[0], buf, sizeof buf)) > 0;) text.append(buf, size_t(n));
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  Sample s;
  char* p = text.data();
  s.x = std::strtod(p, &p);
  s.build = std::strtod(p, &p);
  s.total = std::strtod(p, &p);
  s.peakBytes = std::strtod(p, &p);
  while (*p == ' ') {
    ++p;
    char* eq = std::strchr(p, '=');
    if (!eq) break;
    std::string name(p, eq);
    double sec = std::strtod(eq + 1, &p);
    s.phases.emplace_back(name, sec);
  }
  return s;
}

struct Fit {
  double a = 0, b = 0, r2 = 0;
};
Fit fitLine(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = double(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) { sx += x[i]; sy += y[i]; sxx += x[i] * x[i]; sxy += x[i] * y[i]; }
  Fit f;
  const double den = n * sxx - sx * sx;
  if (den == 0.0) return f;
  f.b = (n * sxy - sx * sy) / den;
  f.a = (sy - f.b * sx) / n;
  double ssRes = 0, ssTot = 0, mean = sy / n;
  for (size_t i = 0; i < x.size(); ++i) { ssRes += std::pow(y[i] - f.a - f.b * x[i], 2); ssTot += std::pow(y[i] - mean, 2); }
  f.r2 = ssTot > 0 ? 1.0 - ssRes / ssTot : 1.0;
  return f;
}

double phase(const Sample& s, const std::string& name) {
  for (const auto& [n, v] : s.phases)
    if (n == name) return v;
  return 0.0;
}

void report(const char* title, const char* xName, const std::vector<Sample>& samples, double xUnit, const char* perUnit) {
  std::printf("\n%s\n%12s %9s %9s %9s %9s %11s %9s %9s %10s %10s\n", title, xName, "build ms", "plan ms", "bvh ms", "setup ms", "rast+sh ms",
              "release", "other ms", "total ms", "peak MiB");
  std::vector<double> x, total, setup, shade, mem;
  for (const Sample& s : samples) {
    double phases = 0;
    for (const auto& [n, v] : s.phases) phases += v;
    std::printf("%12.0f %9.2f %9.2f %9.2f %9.2f %11.2f %9.2f %9.2f %10.2f %10.1f\n", s.x, s.build * 1e3, phase(s, "plan") * 1e3, phase(s, "bvh") * 1e3,
                phase(s, "setup+bin") * 1e3, phase(s, "raster+shade") * 1e3, phase(s, "release") * 1e3, (s.total - phases) * 1e3, s.total * 1e3, s.peakBytes / 1048576.0);
    x.push_back(s.x / xUnit);
    total.push_back(s.total * 1e3);
    setup.push_back(phase(s, "setup+bin") * 1e3);
    shade.push_back(phase(s, "raster+shade") * 1e3);
    mem.push_back(s.peakBytes / 1048576.0);
  }
  auto line = [&](const char* what, const std::vector<double>& y, const char* unit) {
    Fit f = fitLine(x, y);
    std::printf("  fit %-13s = %8.2f %s + %8.3f %s per %s   (R² = %.4f)\n", what, f.a, unit, f.b, unit, perUnit, f.r2);
  };
  line("total", total, "ms");
  line("setup+bin", setup, "ms");
  line("raster+shade", shade, "ms");
  if (std::any_of(samples.begin(), samples.end(), [](const Sample& s) { return phase(s, "bvh") > 0; })) {
    std::vector<double> bvh;
    for (const Sample& s : samples) bvh.push_back(phase(s, "bvh") * 1e3);
    line("bvh", bvh, "ms");
  }
  line("peak memory", mem, "MiB");
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 3, threads = 2;
  bool traced = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--repeats" && i + 1 < argc) repeats = std::atoi(argv[++i]);
    else if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--traced") traced = true;
  }
  std::printf("Glint scaling, %d thread(s), median of %d, %s\n", threads, repeats, traced ? "ray-traced shadows (BVH)" : "raster only");
  std::vector<Sample> byTriangles;
  for (long n : {1000L, 10000L, 100000L, 1000000L, 3000000L, 5000000L, 10000000L})
    byTriangles.push_back(measure(n, 1920, 1080, traced, threads, repeats));
  report("Triangles at 1920×1080", "triangles", byTriangles, 1e6, "M triangles");
  std::vector<Sample> byPixels;
  for (int side : {256, 512, 1024, 2048, 3072, 4096}) {
    Sample s = measure(100000, side, side, traced, threads, repeats);
    s.x = double(side) * side;
    byPixels.push_back(s);
  }
  report("Pixels at 100 k triangles (square films)", "pixels", byPixels, 1e6, "M pixels");
  return 0;
}
