// The HTML report of a closed-loop episode (`tangled demo`, `tangled untangle --out`):
// for each step the RGB view with the chosen action drawn on it (pick, drop, hold), the
// depth view, the inferred rope and crossings, and the ground truth beside them; then a
// summary. The report is a folder: report.html and the images it shows.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tangled/experiments/closed_loop.h"

namespace tangled::experiments {

// Writes `folder`/report.html and its images (step<N>_rgb.png, step<N>_depth.png,
// step<N>_inferred.svg, step<N>_truth.svg), each file atomically, report.html last. The
// episode must have been run with EpisodeOptions::keep_figures (steps without figures
// are listed without images). Creates `folder` if missing; throws tangled::Error when it
// cannot be written.
void WriteEpisodeReport(const std::filesystem::path& folder, const EpisodeResult& episode);

// A move as a strip of small top views (an SVG element; simulator's table frame, x right,
// y up, all at one scale): the rope coloured from end A (blue) to end B (red), higher
// links drawn over lower ones, the pick gripper as a yellow dot and the hold gripper as a
// cyan square (on every frame but the last, at rest). "" for no frame.
std::string MoveStripSvg(const std::vector<StepFigures::MoveFrame>& move, double diameter_m);

// A false-colour picture of a depth image: the height above the plane fitted to all its
// readings (the table), blue for the table to yellow for the highest; grey = no reading.
io::RgbImage DepthColormap(const io::DepthImage& depth);

}  // namespace tangled::experiments
