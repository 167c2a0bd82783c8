// `glint render SCENE --slurm --tiles N -o OUT.exr`: the frame as N horizontal strips rendered by
// the tasks of a Slurm job array (each a `glint render --crop`, bit for bit the full frame's
// pixels), and a job after them that joins the strips with `glint merge` into OUT.exr.
// Everything goes to OUT's folder under OUT-STEM.tiles/: the strips, the two scripts and logs/.
// That folder and the scene's inputs must be on a filesystem every node shares (docs/SCALE_OUT.md).
#pragma once
#include <iosfwd>
#include <string>
#include <vector>

#include "cluster/slurm_job.h"
#include "core/pixel_window.h"

namespace glint {

// The frame's rows in `n` strips on the renderer's 64-row tile boundaries (a tile is rendered
// whole, so a strip edge inside one would render it twice), as even as those allow. Throws
// InputError when the frame has fewer tile rows than `n`.
std::vector<PixelWindow> frameStrips(int width, int height, int n);

struct TileRender {
  std::string scene, output;            // as given; made absolute in the scripts
  std::vector<std::string> renderArgs;  // passed to every strip's glint render (-D, --reference, …)
  int tiles = 0;
};
// The folder the strips, scripts and logs go to: OUT's folder / OUT-STEM.tiles.
std::string tileFolder(const std::string& output);
// Writes the scripts and submits them (or prints the sbatch lines): returns the job ids.
SubmittedJobs submitTileRender(const TileRender& job, int width, int height, const SlurmSettings& settings, std::ostream& out);

}  // namespace glint
