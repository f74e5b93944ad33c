// Small helpers for tests of file readers: a fresh scratch folder, and the text of the InputError a
// call throws.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include <unistd.h>

#include "util/errors.hpp"

namespace demlab::test {

// An empty folder demlab-<prefix>-<name>-<pid> under the temporary directory.
inline std::filesystem::path fresh_dir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / ("demlab-" + prefix + "-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// The message of the InputError `f` throws; "" when it throws none.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace demlab::test
