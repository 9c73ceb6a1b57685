// pixtrace: render 1-spp G-buffer sequences and anti-alias them with the pixel-tracing filter.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "cli_common.h"
#include "pixtrace/core/error.h"
#include "pixtrace/core/memory.h"
#include "pixtrace/core/version.h"

int main(int argc, char** argv) {
  pixtrace::keepFrameBuffersInHeap();
  CLI::App app{"pixtrace: spatio-temporal anti-aliasing of animation by pixel tracing (Shinya)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", pixtrace::kSoftwareName);
  // The same list is in README.md ("Exit codes"); scripts may rely on it.
  app.footer(
      "Exit codes:\n"
      "  0        success (also --help, --version)\n"
      "  1        bad input or output: one line 'pixtrace: error: FILE: what is wrong', nothing half-written\n"
      "  2        internal error (a bug: please report it)\n"
      "  100-127  command-line error (CLI11): 105 invalid value, 106 missing option or command,\n"
      "           107/108 options that need or exclude each other, 109 unexpected argument");
  pixtrace::cli::registerSceneCommands(app);
  pixtrace::cli::registerRunCommand(app);
  pixtrace::cli::registerFilterCommands(app);
  pixtrace::cli::registerEvalCommands(app);
  pixtrace::cli::registerDemoCommand(app);
  pixtrace::cli::registerBenchCommands(app);
  pixtrace::cli::registerMaskCommand(app);
  pixtrace::cli::registerMontageCommand(app);
  pixtrace::cli::registerReportCommand(app);
  pixtrace::cli::registerFarmCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other error: what is wrong, and where to look.
    std::fprintf(stderr, "pixtrace: error: %s (see --help)\n", e.what());
    return e.get_exit_code();
  } catch (const pixtrace::Error& e) {
    std::fprintf(stderr, "pixtrace: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pixtrace: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
