// Small file helpers shared by the programs: atomic writes (temp file + rename, so a reader or a crash
// never sees half a file), whole-file reads, a UTC timestamp for provenance.
#pragma once

#include <filesystem>
#include <string>

namespace demlab {

// Writes text to a temporary beside PATH (unique to the process and call) and renames it over PATH,
// so readers see the old or the new text, never part of one. InputError naming the file if it cannot.
void write_atomic(const std::filesystem::path& path, const std::string& text);
// The whole file; InputError naming it if it cannot be read.
std::string read_file(const std::filesystem::path& path);
// The whole file, or "" if it does not exist or cannot be read.
std::string read_file_or_empty(const std::filesystem::path& path);
// "2026-12-13T15:04:05Z"
std::string utc_now();

}  // namespace demlab
