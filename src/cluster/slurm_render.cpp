#include "cluster/slurm_render.h"

#include <fmt/format.h>

#include <filesystem>
#include <ostream>

#include "core/diagnostics.h"
#include "raster/pass_state.h"

namespace fs = std::filesystem;

namespace glint {

std::vector<PixelWindow> frameStrips(int width, int height, int n) {
  const int tileRows = (height + TileGrid::kTileSize - 1) / TileGrid::kTileSize;
  if (n < 1 || n > tileRows)
    throw InputError(fmt::format("--tiles {}: expected 1 to {} (the {}-pixel-high frame has {} rows of {}-pixel render tiles, and a strip is at least one)",
                                 n, tileRows, height, tileRows, TileGrid::kTileSize));
  std::vector<PixelWindow> strips;
  for (int k = 0; k < n; ++k) {
    const int r0 = int(int64_t(k) * tileRows / n), r1 = int(int64_t(k + 1) * tileRows / n);
    strips.push_back({0, width, r0 * TileGrid::kTileSize, std::min(height, r1 * TileGrid::kTileSize)});
  }
  return strips;
}

std::string tileFolder(const std::string& output) {
  const fs::path out = fs::absolute(output);
  return (out.parent_path() / (out.stem().string() + ".tiles")).string();
}

SubmittedJobs submitTileRender(const TileRender& job, int width, int height, const SlurmSettings& settings, std::ostream& out) {
  const std::vector<PixelWindow> strips = frameStrips(width, height, job.tiles);
  const fs::path dir = tileFolder(job.output);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw RenderError(fmt::format("cannot create {}: {}", dir.string(), ec.message()));
  const std::string glint = glintExecutable();
  // Each task picks its crop window and strip file by $SLURM_ARRAY_TASK_ID from these arrays.
  std::string crops = "crops=(", files = "strips=(";
  std::vector<std::string> stripPaths;
  for (size_t k = 0; k < strips.size(); ++k) {
    const PixelWindow& w = strips[k];
    crops += fmt::format(" {},{},{},{}", w.x0, w.x1, w.y0, w.y1);
    stripPaths.push_back((dir / fmt::format("strip-{:03}.exr", k)).string());
    files += ' ';
    files += shellQuote(stripPaths.back());
  }
  std::vector<std::string> render{glint, "render", fs::absolute(job.scene).string()};
  render.insert(render.end(), job.renderArgs.begin(), job.renderArgs.end());
  render.push_back("--quiet");
  BatchScript tiles{(dir / "render.sbatch").string(), "glint-render", (dir / "logs").string(), "", true};
  tiles.body = crops + " )\n" + files + " )\n" + shellCommand(render) +
               " --crop \"${crops[$SLURM_ARRAY_TASK_ID]}\" -o \"${strips[$SLURM_ARRAY_TASK_ID]}\"";
  writeBatchScript(tiles, settings);
  std::vector<std::string> merge{glint, "merge"};
  merge.insert(merge.end(), stripPaths.begin(), stripPaths.end());
  merge.insert(merge.end(), {"-o", fs::absolute(job.output).string()});
  BatchScript joined{(dir / "merge.sbatch").string(), "glint-merge", (dir / "logs").string(), shellCommand(merge), false};
  writeBatchScript(joined, settings);
  return submitArrayThen(tiles.path, fmt::format("0-{}", strips.size() - 1), joined.path, settings, out);
}

}  // namespace glint
