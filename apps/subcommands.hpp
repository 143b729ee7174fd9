#pragma once
// Each subcommand lives in its own file and registers itself on the root app. A subcommand's
// callback throws the library's typed exceptions (or CliError); main() turns them into a message
// on stderr and an exit code (docs/EXIT_CODES.md).
#include <CLI/CLI.hpp>
#include <stdexcept>
#include <string>

namespace rigidsweep::cli {

/// An error found by the CLI itself (a flag combination, an output path). Exit code 1.
class CliError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

void add_deform_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_quality_command(CLI::App& app);
/// `rigidsweep serve` (docs/SERVE.md); built when cpp-httplib is found (RIGIDSWEEP_HAVE_SERVE).
void add_serve_command(CLI::App& app);

}  // namespace rigidsweep::cli
