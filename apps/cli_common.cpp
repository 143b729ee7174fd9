#include "cli_common.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <rigidsweep/error.hpp>
#include <set>

#include "subcommands.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace rigidsweep::cli {

void add_threads_option(CLI::App& app, std::string& source, std::string_view fallback,
                        const std::string& help) {
  source = std::getenv("OMP_NUM_THREADS") != nullptr ? "OMP_NUM_THREADS" : std::string(fallback);
  app.add_option_function<int>(
         "--threads",
         [&source]([[maybe_unused]] const int& n) {
#ifdef _OPENMP
           omp_set_num_threads(n);
           source = "--threads";
#endif
         },
         help)
      ->check(CLI::Range(1, 4096));
}

namespace {

std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void on_signal(int sig) {
  if (!g_interrupted.exchange(true)) {
    static const char msg[] = "\nrigidsweep: stopping at the next checkpoint (signal again to kill)\n";
    [[maybe_unused]] auto n = ::write(STDERR_FILENO, msg, sizeof msg - 1);
  } else {
    // Second signal: the user insists; die the default way.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
}

}  // namespace

void install_interrupt_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool interrupt_requested() noexcept {
  return g_interrupted.load();
}

void throw_if_interrupted() {
  if (interrupt_requested()) throw Interrupted();
}

void print_note(std::string_view message) {
  fmt::print(stderr, "rigidsweep: note: {}\n", message);
}
void print_warning(std::string_view message) {
  fmt::print(stderr, "rigidsweep: warning: {}\n", message);
}
bool stderr_is_terminal() noexcept {
  return ::isatty(STDERR_FILENO) == 1;
}

ProgressLine::ProgressLine(bool enabled, double delay_seconds)
    : enabled_(enabled && stderr_is_terminal()),
      delay_(delay_seconds),
      start_(std::chrono::steady_clock::now()) {}

ProgressLine::~ProgressLine() {
  clear();
}

void ProgressLine::update(std::string_view text) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - start_).count() < delay_) return;
  if (shown_ > 0 && std::chrono::duration<double>(now - last_).count() < 0.1) return;
  last_ = now;
  const std::string line = fmt::format("rigidsweep: {}", text);
  // Pad with blanks so a shorter line fully covers the previous one.
  const std::size_t pad = shown_ > line.size() ? shown_ - line.size() : 0;
  fmt::print(stderr, "\r{}{}", line, std::string(pad, ' '));
  std::fflush(stderr);
  shown_ = line.size();
}

void ProgressLine::clear() {
  if (!enabled_ || shown_ == 0) return;
  fmt::print(stderr, "\r{}\r", std::string(shown_, ' '));
  std::fflush(stderr);
  shown_ = 0;
}

void check_output_path(const std::filesystem::path& path, std::string_view what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.empty()) throw CliError(fmt::format("the {} path is empty", what));
  if (fs::is_directory(path, ec)) {
    throw IoError(fmt::format("cannot write the {} '{}': it is a folder", what, path.string()));
  }
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::exists(folder, ec)) {
    throw IoError(fmt::format("cannot write the {} '{}': folder '{}' does not exist", what, path.string(),
                              folder.string()));
  }
  if (!fs::is_directory(folder, ec)) {
    throw IoError(
        fmt::format("cannot write the {} '{}': '{}' is not a folder", what, path.string(), folder.string()));
  }
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    throw IoError(fmt::format("cannot write the {} '{}': folder '{}' is not writable ({})", what,
                              path.string(), folder.string(), std::strerror(errno)));
  }
}

void check_distinct_outputs(const std::vector<std::filesystem::path>& paths) {
  std::set<std::filesystem::path> seen;
  for (const auto& p : paths) {
    if (p.empty()) continue;
    std::error_code ec;
    auto key = std::filesystem::weakly_canonical(p, ec);
    if (ec) key = std::filesystem::absolute(p, ec);
    key = key.lexically_normal();
    if (!seen.insert(key).second) {
      throw CliError(fmt::format("'{}' is given as two different outputs", p.string()));
    }
  }
}

StagedOutputs::~StagedOutputs() {
  for (const Entry& e : entries_) {
    if (e.done) continue;
    std::error_code ec;
    if (e.folder.empty()) {
      std::filesystem::remove(e.temporary, ec);
    } else {
      std::filesystem::remove_all(e.folder, ec);
    }
  }
}

std::filesystem::path StagedOutputs::stage(const std::filesystem::path& target) {
  const std::filesystem::path folder =
      target.has_parent_path() ? target.parent_path() : std::filesystem::path();
  const std::string name = fmt::format(".{}.staged-{}-{}{}", target.filename().string(), ::getpid(),
                                       entries_.size(), target.extension().string());
  Entry e{target, folder / name, false, {}};
  std::string ext = target.extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (ext == ".pvtu") {
    // The pieces are named after the master: stage them all under their final names.
    e.folder = folder / name;
    e.temporary = e.folder / target.filename();
    std::error_code ec;
    std::filesystem::create_directory(e.folder, ec);
    if (ec) throw IoError(fmt::format("cannot write '{}': {}", target.string(), ec.message()));
  }
  entries_.push_back(e);
  return entries_.back().temporary;
}

void StagedOutputs::commit_all() {
  for (Entry& e : entries_) {
    std::error_code ec;
    if (!std::filesystem::exists(e.temporary, ec)) {
      throw IoError(fmt::format("internal: staged output for '{}' was not written", e.target.string()));
    }
    if (!e.folder.empty()) {
      // Nothing moves if a piece cannot go where it belongs.
      for (const auto& f : std::filesystem::directory_iterator(e.folder, ec)) {
        const std::filesystem::path to = e.target.parent_path() / f.path().filename();
        if (std::filesystem::is_directory(to))
          throw IoError(fmt::format("cannot write '{}' (a piece of '{}'): a folder of that name exists",
                                    to.string(), e.target.string()));
      }
      // The pieces first, the master (which names them) last.
      for (const auto& f : std::filesystem::directory_iterator(e.folder, ec)) {
        if (f.path().filename() == e.target.filename()) continue;
        std::filesystem::rename(f.path(), e.target.parent_path() / f.path().filename(), ec);
        if (ec) break;
      }
      if (ec)
        throw IoError(
            fmt::format("cannot move the pieces of '{}' into place: {}", e.target.string(), ec.message()));
    }
    std::filesystem::rename(e.temporary, e.target, ec);
    if (ec) {
      throw IoError(
          fmt::format("cannot move the output into place at '{}': {}", e.target.string(), ec.message()));
    }
    if (!e.folder.empty()) std::filesystem::remove(e.folder, ec);
    e.done = true;
  }
}

std::string naming_target(std::string message, const std::filesystem::path& temporary,
                          const std::filesystem::path& target) {
  const std::string from = temporary.string(), to = target.string();
  for (std::size_t at = message.find(from); !from.empty() && at != std::string::npos;
       at = message.find(from, at + to.size()))
    message.replace(at, from.size(), to);
  return message;
}

void add_vtu_write_flags(CLI::App& sub, MeshWriteOptions& o, const std::string& group) {
  // The name becomes the enum's number before CLI11 converts it; anything else is refused by name.
  const CLI::Validator names(
      [](std::string& s) -> std::string {
        static const std::map<std::string, std::string> number{
            {"ascii", "0"}, {"binary", "1"}, {"appended", "2"}};
        const auto it = number.find(s);
        if (it == number.end()) return fmt::format("must be ascii, binary or appended, not '{}'", s);
        s = it->second;
        return {};
      },
      "", "vtu_encoding");
  sub.add_option("--vtu-encoding", o.vtu_encoding,
                 "Data arrays of .vtu output: ascii, binary (inline base64) or appended (raw binary after "
                 "the XML, which ParaView reads fastest)")
      ->transform(names)
      ->type_name("ascii|binary|appended")
      ->default_str("ascii")
      ->group(group);
  sub.add_flag("--compress", o.compress,
               "zlib-compress the .vtu data arrays (with --vtu-encoding binary or appended)")
      ->group(group);
}

void check_vtu_write_flags(const MeshWriteOptions& o, MeshFormat output) {
  const bool vtu_flags = o.vtu_encoding != VtuEncoding::ascii || o.compress;
  if (vtu_flags && output != MeshFormat::vtu && output != MeshFormat::pvtu)
    throw CliError("--vtu-encoding and --compress apply to .vtu and .pvtu output only");
  if (o.compress && o.vtu_encoding == VtuEncoding::ascii)
    throw CliError("--compress needs --vtu-encoding binary or appended (ASCII data is not compressed)");
}

std::string short_number(double v) {
  if (!std::isfinite(v)) return fmt::format("{}", v);
  const double a = std::abs(v);
  if (a != 0.0 && (a < 1e-3 || a >= 1e6)) return fmt::format("{:.3e}", v);
  return fmt::format("{:.4g}", v);
}

}  // namespace rigidsweep::cli
