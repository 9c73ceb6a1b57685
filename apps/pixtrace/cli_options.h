// The option groups several commands share: how a G-buffer is rendered (render, run) and
// how the filter runs (filter, run, demo). Names, defaults and help come from the library's
// settings and name tables, so every command spells them the same way.
#pragma once

#include "pixtrace/scene/scene_io.h"

#include <string>

#include <CLI/CLI.hpp>

#include "cli_common.h"
#include "pixtrace/core/error.h"
#include "pixtrace/filter/settings.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace::cli {

/// A choice option backed by a name table: the value, checked against the table by CLI11.
template <typename E>
CLI::Option* addChoice(CLI::App* cmd, const std::string& flags, E& value, const std::vector<NamedValue<E>>& table,
                       const std::string& help, const std::string& what) {
  return cmd
      ->add_option_function<std::string>(
          flags,
          [&value, &table, what](const std::string& name) {
            try {
              value = parseNamed(table, name, what);
            } catch (const Error& e) {
              throw CLI::ValidationError(e.what());
            }
          },
          help + " (" + choicesHelp(table) + ")")
      ->default_str(nameOf(table, value));
}

/// The scene and image options of commands that render: SCENE, --frames, --width, --height, --seed.
struct SceneOptions {
  std::string scene, frames;
  int width = 0, height = 0;  ///< 0: the scene's default.
  uint64_t seed = 1;
  SceneLoadOptions load;  ///< --animation, --fps.
};
/// Adds SCENE (required), --frames, --width, --height, --seed, --animation and --fps.
void addSceneOptions(CLI::App* cmd, SceneOptions& o);

/// The G-buffer options of render and run: jitter, compression, stored shadow buffers, AOVs.
struct GBufferOptions {
  GBufferRenderSettings settings;
  bool shadowBuffers = false;
};
/// Adds --jitter, --compression, --shadow-buffers, --shadow-buffer-size and --aovs.
void addGBufferOptions(CLI::App* cmd, GBufferOptions& o);

/// Adds --handles (N or 'auto'), shown with `handles`'s value as its default.
void addHandlesOption(CLI::App* cmd, int& handles);

/// Loads the scene and resolves frames, size and shadow-buffer size into settings.
Scene resolveGBufferSettings(const SceneOptions& scene, GBufferOptions& gbuffer);

/// The filter's options; `window` is text for "auto".
struct FilterOptions {
  FilterSettings settings;
  bool noOpticalPaths = false;
  size_t maxMemoryBytes = 0;  ///< --max-memory, resolved (0: no limit).
  FilteredOutputs outputs;    ///< --coverage-aov.
  CLI::Option* strata = nullptr;  ///< --strata, to tell a value given from the default.
};
/// Adds -T/--window, --kernel, --reshade, --shadows, --shadow-map-size, --flow-depth-tolerance, --no-optical-paths,
/// --internal-reflections, --max-memory, --coverage-aov.
void addFilterOptions(CLI::App* cmd, FilterOptions& o);
/// The settings the options give.
FilterSettings filterSettingsOf(const FilterOptions& o);
/// Warns (unless `quiet`) of what the options ask for that the filter will not do: --strata
/// plane given with a kernel wider than the box, which keeps 2x2 (filter.cpp, resolveSettings).
void warnOfIgnoredFilterOptions(const FilterOptions& o, bool quiet);

}  // namespace pixtrace::cli
