#pragma once
// The `interplay scale` subcommand (scaling study over agents, particles and threads).

#include <CLI/CLI.hpp>

#include <functional>

namespace interplay::cli {

/// Registers `scale` on the app; the returned function runs it when it was chosen (exit code).
std::function<int()> addScaleCommand(CLI::App& app);

}  // namespace interplay::cli
