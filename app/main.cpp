#include <cstdio>
#include <exception>
#include <stdexcept>
#include <vector>

#include "commands.h"
#include "palpa/core/load_error.h"

int main(int argc, char** argv) {
  CLI::App app{"Palpa: a surgical-simulation trainer for tissue handling"};
  app.require_subcommand(1);
  std::vector<std::pair<CLI::App*, palpa::app::Action>> commands;
  const palpa::app::Action simulate = palpa::app::addSimulateCommand(app);
  commands.emplace_back(app.get_subcommand("simulate"), simulate);
  const palpa::app::Action organs = palpa::app::addOrgansCommand(app);
  commands.emplace_back(app.get_subcommand("organs"), organs);
  const palpa::app::Action servoCheck = palpa::app::addServoCheckCommand(app);
  commands.emplace_back(app.get_subcommand("servo-check"), servoCheck);
  const palpa::app::Action score = palpa::app::addScoreCommand(app);
  commands.emplace_back(app.get_subcommand("score"), score);
  const palpa::app::Action train = palpa::app::addTrainCommand(app);
  commands.emplace_back(app.get_subcommand("train"), train);
  const palpa::app::Action review = palpa::app::addReviewCommand(app);
  commands.emplace_back(app.get_subcommand("review"), review);
  const palpa::app::Action bench = palpa::app::addBenchCommand(app);
  commands.emplace_back(app.get_subcommand("bench"), bench);
  const palpa::app::Action sync = palpa::app::addSyncCommand(app);
  commands.emplace_back(app.get_subcommand("sync"), sync);
  const palpa::app::Action lists = palpa::app::addSessionsCommands(app);
  for (const char* name : {"sessions", "trainees", "report", "samples"}) {
    commands.emplace_back(app.get_subcommand(name), lists);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (const auto& [command, action] : commands) {
      if (command->parsed()) return action();
    }
  } catch (const palpa::LoadError& e) {
    std::fprintf(stderr, "palpa: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "palpa: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "palpa: error: %s\n", e.what());
    return 1;
  }
  return 1;
}
