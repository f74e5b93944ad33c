// Helpers for the integration tests that run the real demlab binary (DEMLAB_BINARY, set by CMake).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

#include <sys/wait.h>

#include "util/files.hpp"

namespace demlab::test {

// A file's text, empty when it does not exist (demlab::read_file_or_empty).
inline std::string read(const std::filesystem::path& p) { return read_file_or_empty(p); }

// Runs `demlab ARGS` with stdout and stderr to `log`; returns the exit status (-1 when killed).
inline int demlab(const std::string& args, const std::filesystem::path& log) {
  const int st = std::system((std::string(DEMLAB_BINARY) + " " + args + " > '" + log.string() + "' 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

}  // namespace demlab::test
