// SPDX-License-Identifier: MIT
// The standard views of a run file, shared by `render` and `run`: top, oblique, trajectory (top
// and side), crater outline, snapshots.
#pragma once

#include <string>

#include "core/report.h"
#include "io/run_file.h"
#include "render/views.h"

namespace cratersim::pipeline {

/// `RUN_<suffix>.png` beside the run file.
std::string default_view_path(const std::string& run_path, const std::string& suffix);

/// Refuses, before anything is read or drawn, outputs that could not be written: `out` (when
/// given) must name a `.png` file in a writable folder, not a folder, not read-only; without it,
/// the folder of the run file must take RUN_<view>.png.
/// \throws InputError naming --out (or the default path) and the reason.
void check_view_outputs(const std::string& run_path, const std::string& view, const std::string& plane,
                        const std::string& out);

/// Renders one view ("top", "oblique", "trajectory" with plane "top" or "side", "outline",
/// "snapshots") of `run` (read from `run_path`) to `out` (empty: default_view_path) and describes
/// each image written as a child of `images` (path, size, grains drawn, elevation range, time).
/// \throws InputError when the run lacks what the view needs; RenderError, IoError.
void render_view(const io::RunFile& run, const std::string& run_path, const std::string& view, const std::string& plane,
                 render::ViewOptions vo, const std::string& out, Report& images);

}  // namespace cratersim::pipeline
