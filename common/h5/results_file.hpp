// The results file: one HDF5 file per run, written by the load-controller (the run's owner).
// Layout (docs/results.md):
//   /scenario                     the scenario's TOML text (string dataset)
//   /provenance                   group; attributes version, commit, seed, host, started, command
//   /load_steps/<column>          1-D extendable datasets, one row per load step
//   /snapshots/frame_NNNNNN/...   particles (id, material, radius, position (n,3), velocity,
//                                 displacement) and contacts/ (i, j, force (m,3), point (m,3),
//                                 normal_force, overlap); attributes load_index, load_kPa, ...
//   /chains/frame_NNNNNN/...      the analyzer's report for that snapshot
// Crash safety: the file is flushed after every load step (HDF5 1.10, default file format: a file
// flushed this way opens normally after kill -9, measured in docs/reference/ecosystem.md §5), so it
// always holds every completed step. No HDF5 types in this header.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace demlab::h5 {

class ResultsFile {
 public:
  enum class Mode { kCreate, kAppend };
  ResultsFile(const std::string& path, Mode mode);
  ~ResultsFile();
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;

  const std::string& path() const { return path_; }
  // Writes a string dataset (replacing one of that name).
  void write_text(const std::string& name, const std::string& text);
  // Attributes on a group or dataset (created as a group if missing).
  void set_attr(const std::string& object, const std::string& name, const std::string& value);
  void set_attr(const std::string& object, const std::string& name, double value);
  void set_attr(const std::string& object, const std::string& name, long long value);
  // Appends one value to each named 1-D column of a table group (columns created on first use).
  void append_row(const std::string& table, const std::vector<std::pair<std::string, double>>& row);
  // Rows in a table (0 if absent); truncates every column of the table to n rows.
  long long table_rows(const std::string& table);
  void truncate_table(const std::string& table, long long rows);
  // Arrays of shape (rows) or (rows, cols), chunked, deflate 1 + shuffle when compress.
  void write_array(const std::string& name, const double* data, long long rows, int cols, bool compress = true);
  void write_array(const std::string& name, const std::int32_t* data, long long rows, int cols, bool compress = true);
  bool exists(const std::string& name);
  void remove(const std::string& name);
  // Names of the members of a group (empty if absent).
  std::vector<std::string> members(const std::string& group);
  void flush();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
};

// Rewrites the XDMF sidecar `xmf_path` for the snapshots in the results file (particles as
// Polyvertex with radius, id, velocity, displacement; grain-grain contacts as Polyline with the normal
// force), a temporal collection over the frames. Written to a temporary name and renamed.
struct XdmfFrame {
  std::string group;        // "/snapshots/frame_000003"
  double time = 0;          // simulated time [s]
  long long particles = 0;
  long long contacts = 0;   // grain-grain contacts (the Polyline topology)
  long long contacts_all = 0;
};
void write_xdmf(const std::string& xmf_path, const std::string& h5_name, const std::vector<XdmfFrame>& frames);

}  // namespace demlab::h5
