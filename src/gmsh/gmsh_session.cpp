#include "gmsh_session.hpp"

#include <gmsh.h>
#include <unistd.h>

namespace rigidsweep::gmsh_detail {

std::mutex& gmsh_mutex() {
  static std::mutex m;
  return m;
}

GmshSession::GmshSession() {
  gmsh::initialize(0, nullptr, /*readConfigFiles=*/false);
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::option::setNumber("General.Verbosity", 0);
}

GmshSession::~GmshSession() {
  try {
    gmsh::finalize();
  } catch (...) {
    // Nothing sensible to do while unwinding.
  }
}

CapturedStdout::CapturedStdout() {
  std::fflush(stdout);
  file_ = std::tmpfile();
  saved_ = dup(1);
  if (file_ && saved_ >= 0) dup2(fileno(file_), 1);
}

CapturedStdout::~CapturedStdout() {
  restore();
  if (file_) std::fclose(file_);
}

void CapturedStdout::restore() {
  if (saved_ < 0) return;
  std::fflush(stdout);
  dup2(saved_, 1);
  close(saved_);
  saved_ = -1;
}

std::string CapturedStdout::error_line() {
  restore();
  if (!file_) return {};
  std::rewind(file_);
  char buf[1024];
  while (std::fgets(buf, sizeof buf, file_)) {
    const std::string line(buf);
    if (line.find("ERR") == std::string::npos && line.find("rror") == std::string::npos) continue;
    std::string clean;
    for (std::size_t i = 0; i < line.size(); ++i) {
      if (line[i] == '\x1b') {  // an ANSI colour sequence: ESC [ ... m
        while (i < line.size() && line[i] != 'm') ++i;
        continue;
      }
      if (line[i] != '*' && line[i] != '\n') clean += line[i];
    }
    const auto b = clean.find_first_not_of(' '), e = clean.find_last_not_of(' ');
    return b == std::string::npos ? std::string() : clean.substr(b, e - b + 1);
  }
  return {};
}

}  // namespace rigidsweep::gmsh_detail
