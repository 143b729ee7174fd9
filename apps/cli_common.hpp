#pragma once
// Shared pieces of the subcommands: interruption (SIGINT/SIGTERM), messages on stderr, a progress
// line on terminals, and staged outputs that appear all together or not at all.
#include <chrono>
#include <filesystem>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "subcommands.hpp"
#include "util/stopwatch.hpp"

// Set by apps/CMakeLists.txt from the project version; the fallback is for builds outside it.
#ifndef RIGIDSWEEP_VERSION
#define RIGIDSWEEP_VERSION "0.1.0"
#endif

namespace rigidsweep::cli {

// ---- interruption ----------------------------------------------------------------------------

/// Thrown when the user interrupted the run; main() prints it and exits 130.
class Interrupted : public std::runtime_error {
public:
  Interrupted() : std::runtime_error("interrupted: no output was written") {}
};

/// SIGINT and SIGTERM set a flag (a second one kills the process the default way).
void install_interrupt_handlers();
bool interrupt_requested() noexcept;
/// \throw Interrupted if a signal arrived
void throw_if_interrupted();

// ---- threads ---------------------------------------------------------------------------------

/// The global `--threads N` of rigidsweep and rigidsweep-mpi (1..4096, given before the
/// subcommand): sets OpenMP's thread count. `source` says where the count comes from: now
/// "OMP_NUM_THREADS" when that is set, else `fallback`; "--threads" once the option is parsed.
void add_threads_option(CLI::App& app, std::string& source, std::string_view fallback,
                        const std::string& help);

// ---- messages --------------------------------------------------------------------------------

/// "rigidsweep: note: ..." / "rigidsweep: warning: ..." on stderr.
void print_note(std::string_view message);
void print_warning(std::string_view message);
bool stderr_is_terminal() noexcept;

/// A single carriage-return-updated status line on stderr. Silent unless enabled and stderr is a
/// terminal; shows nothing during the first `delay` so short runs stay quiet.
class ProgressLine {
public:
  explicit ProgressLine(bool enabled, double delay_seconds = 0.5);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  /// Shows `text` (throttled to about ten updates a second).
  void update(std::string_view text);
  /// Erases the line.
  void clear();
  bool enabled() const noexcept { return enabled_; }

private:
  bool enabled_;
  double delay_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_{};
  std::size_t shown_ = 0;  // characters currently on the line
};

using util::Stopwatch;

// ---- outputs ---------------------------------------------------------------------------------

/// Checks before any work that `path` can be created: its folder exists and is writable and the
/// path is not a folder. `what` names the output in messages ("output mesh", "report").
/// \throw IoError
void check_output_path(const std::filesystem::path& path, std::string_view what);

/// \throw CliError if two outputs are the same file
void check_distinct_outputs(const std::vector<std::filesystem::path>& paths);

/// `message` with every mention of `temporary` replaced by `target`.
std::string naming_target(std::string message, const std::filesystem::path& temporary,
                          const std::filesystem::path& target);

/// Outputs written to hidden temporaries next to their targets (same extension, so writers that
/// choose the format by extension still work), renamed into place only by commit_all(). Destroyed
/// without commit_all() (an error, an interruption), every temporary is removed and previous files
/// at the targets stay as they were.
class StagedOutputs {
public:
  StagedOutputs() = default;
  ~StagedOutputs();
  StagedOutputs(const StagedOutputs&) = delete;
  StagedOutputs& operator=(const StagedOutputs&) = delete;

  /// Temporary path to write `target` to.
  std::filesystem::path stage(const std::filesystem::path& target);
  /// Runs `write(temporary)` for `target`; an IoError from it (a full disk) names `target`, not
  /// the hidden temporary.
  template <class Write>
  void write(const std::filesystem::path& target, Write&& write) {
    const std::filesystem::path temporary = stage(target);
    try {
      write(temporary);
    } catch (const IoError& e) {
      throw IoError(naming_target(naming_target(e.what(), temporary, target), entries_.back().folder,
                                  target.parent_path()));
    }
  }
  /// Renames every staged file to its target. \throw IoError (the remaining ones are removed)
  void commit_all();

private:
  struct Entry {
    std::filesystem::path target;
    std::filesystem::path temporary;
    bool done = false;
    /// A .pvtu (a master and its pieces) is staged as a hidden folder holding files of the final
    /// names; commit_all() moves them beside the target, the master last.
    std::filesystem::path folder;
  };
  std::vector<Entry> entries_;
};

// ---- what the subcommands read and write (their help texts; tests/apps/help_readers_test.py
// checks the lists against what the readers accept) ---------------------------------------------

/// Extensions read_poly_mesh() takes, and read_hex_mesh().
inline constexpr const char* kPlanarInputs = ".obj .off .msh .vtk .vtu";
inline constexpr const char* kHexInputs = ".msh .vtk .vtu .pvtu";

/// The .vtu output flags, bound into MeshWriteOptions: --vtu-encoding ascii|binary|appended and
/// --compress (zlib; binary or appended only).
void add_vtu_write_flags(CLI::App& sub, MeshWriteOptions& o, const std::string& group);
/// \throw CliError when they were given for an output that is not .vtu, or --compress with ascii
void check_vtu_write_flags(const MeshWriteOptions& o, MeshFormat output);

/// A short human-readable number: 3 significant digits, scientific when tiny or huge.
std::string short_number(double v);

}  // namespace rigidsweep::cli
