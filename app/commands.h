#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace palpa::app {

// Each subcommand registers its options and returns the action to run when it was chosen;
// the action returns the process exit code.
using Action = std::function<int()>;

Action addSimulateCommand(CLI::App& app);
Action addOrgansCommand(CLI::App& app);
Action addServoCheckCommand(CLI::App& app);
Action addScoreCommand(CLI::App& app);
// sessions, trainees, report and samples: one action for the four.
Action addSessionsCommands(CLI::App& app);
Action addTrainCommand(CLI::App& app);
Action addReviewCommand(CLI::App& app);
Action addBenchCommand(CLI::App& app);
Action addSyncCommand(CLI::App& app);

}  // namespace palpa::app
