// Read-only access to an HDF5 file: what `demlab gap` reads of a results file (the snapshots) and of an
// observation's fields.h5. Every failure is an InputError naming the file and the object at fault.
// No HDF5 types in this header.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace demlab::h5 {

// A numeric dataset read as doubles (any integer or float type is converted), with its shape.
struct Array {
  std::vector<double> values;          // row-major
  std::vector<std::size_t> shape;      // empty for a scalar
  std::size_t rows() const { return shape.empty() ? 1 : shape[0]; }
  std::size_t cols() const { return shape.size() < 2 ? 1 : shape[1]; }
};

class Reader {
 public:
  explicit Reader(const std::string& path);   // InputError if missing or not HDF5
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  const std::string& path() const { return path_; }
  bool exists(const std::string& name) const;   // a group or dataset at this path
  std::vector<std::string> members(const std::string& group) const;   // names, in name order; empty if absent
  Array read(const std::string& dataset) const;   // InputError if absent or not numeric
  // A numeric scalar attribute of a group or dataset; nullopt when the attribute is absent.
  std::optional<double> attr(const std::string& object, const std::string& name) const;
  // The same attribute when it must be there: InputError "<file>: <object> lacks the attribute <name>".
  double require_attr(const std::string& object, const std::string& name) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
};

}  // namespace demlab::h5
