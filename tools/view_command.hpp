#pragma once
// `interplay view`: the replay of one track file with the models' beliefs and predictions as one
// self-contained HTML page (docs/view.md); the same pages for `interplay eval --view` and the demo.

#include "eval_command.hpp"
#include "interplay/eval/evaluation.hpp"
#include "interplay/eval/view_data.hpp"

#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace interplay::cli {

/// Registers `view` on the app; the returned function runs it when it was chosen (exit code, or -1
/// when another subcommand was chosen).
std::function<int()> addViewCommand(CLI::App& app);

/// The name a page shows for a map given as a path or builtin:NAME.
std::string mapDisplayName(const std::string& map_spec);

/// DIR/NAME.html for every track file NAME.csv (DIR is created). Throws InputError when a page
/// exists and force is false, or when two track files have the same name.
std::vector<std::string> viewPagePaths(const std::string& dir, const std::vector<std::string>& track_paths, bool force);

/// The pages of `eval --view`: every model of the evaluation, predictions to the longest horizon,
/// errors at every horizon, one prediction per sample period.
ViewOptions evalViewOptions(const EvalOptions& options, const std::string& map_spec);

/// evaluate() with a ViewRecorder that writes the page of files[i] to pages[i] (replacing it).
EvalReport evaluateWithPages(std::shared_ptr<const Map> map, const std::vector<TrackFile>& files, EvalOptions options,
                             const ViewOptions& view, const std::vector<std::string>& pages);

/// One page of one track file, as `interplay view` makes it: `options` holds the filter, the
/// models, the rollouts and the progress; the page predicts every `every_s` for every vehicle in
/// the scene, to `horizon_s`, with errors at every whole second up to it. Replaces `out`.
void writeViewPage(std::shared_ptr<const Map> map, const std::string& map_spec, LoadedTracks tracks, EvalOptions options,
                   double horizon_s, double every_s, const std::string& out);

/// "wrote PATH (SIZE MB)" for every page.
void printWrittenPages(const std::vector<std::string>& pages);

}  // namespace interplay::cli
