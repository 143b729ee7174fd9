// rigidsweep: the command-line tool. Each subcommand registers itself (subcommands.hpp); this file
// owns the root app, the signal handlers and the mapping of exceptions to exit codes
// (docs/EXIT_CODES.md).
#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <new>
#include <rigidsweep/error.hpp>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "cli_common.hpp"
#include "subcommands.hpp"

namespace {

namespace exit_code {
constexpr int ok = 0;
constexpr int invalid_input = 1;
constexpr int no_valid_result = 2;
constexpr int io = 3;
constexpr int internal = 4;
constexpr int interrupted = 130;
}  // namespace exit_code

constexpr const char* description =
    "rigidsweep deforms planar triangle, quad and mixed meshes as rigidly as possible and uses\n"
    "that to build all-hexahedral meshes by sweeping.\n"
    "\n"
    "The deformation minimises scale-invariant intrinsic variables (SIIV) plus an elastic\n"
    "(as-rigid-as-possible) energy with handle vertices as constraints; every result is checked\n"
    "for inverted elements. The sweep projects a source mesh onto a target outline layer by layer\n"
    "and stacks the layers into hexahedra.\n";

constexpr const char* footer =
    "\n"
    "Run 'rigidsweep SUBCOMMAND --help' for a subcommand's options.\n"
    "Exit codes: 0 ok, 1 invalid input, 2 no valid result possible, 3 I/O error,\n"
    "4 internal error, 130 interrupted (docs/EXIT_CODES.md).";

std::string version_text() {
#ifdef RIGIDSWEEP_HAVE_GMSH
  constexpr const char* gmsh = "yes";
#else
  constexpr const char* gmsh = "no";
#endif
  return fmt::format("rigidsweep {}\noutline meshing (Gmsh SDK): {}", RIGIDSWEEP_VERSION, gmsh);
}

/// libgomp's default wait keeps idle workers spinning after each parallel region (CHOLMOD's, the
/// setup's); on a busy machine two threads then cost more than one (docs/BENCHMARKS.md "Threads on a
/// busy machine"). libgomp reads the policy once, when it is loaded, so the tool re-executes itself
/// with OMP_WAIT_POLICY=passive unless the user chose a policy or a spin count.
void passive_openmp_wait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr || std::getenv("GOMP_SPINCOUNT") != nullptr) return;
  if (setenv("OMP_WAIT_POLICY", "passive", 1) != 0) return;
  execv("/proc/self/exe", argv);
  // Only on failure (no /proc): carry on with libgomp's default.
}

/// Where the thread count came from, for --version (--threads sets it when it is parsed).
std::string g_threads_source;

std::string openmp_text() {
#ifdef _OPENMP
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  const char* spin = std::getenv("GOMP_SPINCOUNT");
  return fmt::format("\nOpenMP: {} thread{} ({}), wait policy {}{}", omp_get_max_threads(),
                     omp_get_max_threads() == 1 ? "" : "s", g_threads_source,
                     policy ? policy : "libgomp's default",
                     spin ? fmt::format(", GOMP_SPINCOUNT {}", spin) : "");
#else
  return "\nOpenMP: no (one thread)";
#endif
}

std::string full_version_text() {
  return version_text() + openmp_text();
}

/// Prints "rigidsweep: KIND: WHAT" (or "rigidsweep: WHAT" for an empty kind) and returns code.
int report(int code, std::string_view kind, const char* what) {
  std::fflush(stdout);
  if (kind.empty()) {
    fmt::print(stderr, "rigidsweep: {}\n", what);
  } else {
    fmt::print(stderr, "rigidsweep: {}: {}\n", kind, what);
  }
  return code;
}

int exit_code_of(rigidsweep::ErrorKind kind) {
  switch (kind) {
    case rigidsweep::ErrorKind::invalid_input:
      return exit_code::invalid_input;
    case rigidsweep::ErrorKind::no_valid_result:
      return exit_code::no_valid_result;
    case rigidsweep::ErrorKind::io:
      return exit_code::io;
    case rigidsweep::ErrorKind::internal:
      break;
  }
  return exit_code::internal;
}

}  // namespace

int main(int argc, char** argv) {
  passive_openmp_wait(argv);
  rigidsweep::cli::install_interrupt_handlers();
  CLI::App app{description, "rigidsweep"};
  app.footer(footer);
  // Given before the subcommand; its callback runs before the subcommand's (CLI11 processes the
  // app's options first), and before --version is printed.
  rigidsweep::cli::add_threads_option(
      app, g_threads_source, "all cores: OpenMP's default",
      "OpenMP threads (default: OMP_NUM_THREADS, else all cores; the results are the same for any "
      "count). Give it before the subcommand: rigidsweep --threads 1 deform ...");
  app.set_version_flag(
      "--version", [] { return full_version_text(); }, "Print the version and exit");
  app.require_subcommand(1);
  app.get_formatter()->column_width(34);

  try {
    rigidsweep::cli::add_deform_command(app);
    rigidsweep::cli::add_sweep_command(app);
    rigidsweep::cli::add_quality_command(app);
#ifdef RIGIDSWEEP_HAVE_SERVE
    rigidsweep::cli::add_serve_command(app);
#endif
  } catch (const std::exception& e) {
    return report(exit_code::internal, "internal error", e.what());
  }

  if (argc <= 1) {
    fmt::print(stderr, "{}", app.help());
    return exit_code::invalid_input;
  }
  // CLI11 would only say "A subcommand is required" for a misspelt one.
  if (const std::string first = argv[1]; !first.empty() && first[0] != '-') {
    std::string known;
    bool found = false;
    for (const CLI::App* sub : std::as_const(app).get_subcommands([](const CLI::App*) { return true; })) {
      found = found || sub->check_name(first);
      known += (known.empty() ? "" : ", ") + sub->get_name();
    }
    if (!found) {
      fmt::print(stderr, "rigidsweep: error: unknown subcommand '{}' (expected one of: {})\n", first, known);
      return exit_code::invalid_input;
    }
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version arrive here too, with exit code 0.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::fflush(stdout);
    fmt::print(
        stderr,
        "rigidsweep: error: {}\nRun 'rigidsweep --help' or 'rigidsweep SUBCOMMAND --help' for usage.\n",
        e.what());
    return exit_code::invalid_input;
  } catch (const rigidsweep::cli::Interrupted& e) {
    return report(exit_code::interrupted, "", e.what());
  } catch (const rigidsweep::cli::CliError& e) {
    return report(exit_code::invalid_input, "error", e.what());
  } catch (const rigidsweep::Error& e) {
    const int code = exit_code_of(e.kind());
    return report(code, code == exit_code::internal ? "internal error" : "error", e.what());
  } catch (const std::filesystem::filesystem_error& e) {
    return report(exit_code::io, "error", e.what());
  } catch (const std::bad_alloc&) {
    return report(exit_code::internal, "internal error", "out of memory");
  } catch (const std::exception& e) {
    return report(exit_code::internal, "internal error", e.what());
  } catch (...) {
    return report(exit_code::internal, "internal error", "unknown exception");
  }
  // A signal that arrives after the outputs were committed does not undo them: still a success.
  return exit_code::ok;
}
