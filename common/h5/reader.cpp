#include "h5/reader.hpp"

#include <filesystem>
#include <sstream>

#include <hdf5.h>

#include "h5/links.hpp"

#include "util/errors.hpp"

namespace demlab::h5 {

struct Reader::Impl {
  hid_t file = -1;
  bool link_exists(const std::string& name) const { return detail::link_exists(file, name); }
};

Reader::Reader(const std::string& path) : impl_(std::make_unique<Impl>()), path_(path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);   // errors are reported as InputError below
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such file");
  impl_->file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (impl_->file < 0) throw InputError(path + ": not an HDF5 file, or damaged (or open for writing by another process)");
}

Reader::~Reader() {
  if (impl_ && impl_->file >= 0) H5Fclose(impl_->file);
}

bool Reader::exists(const std::string& name) const { return name == "/" || impl_->link_exists(name); }

std::vector<std::string> Reader::members(const std::string& group) const {
  std::vector<std::string> out;
  if (!exists(group)) return out;
  hid_t g = H5Gopen2(impl_->file, group.c_str(), H5P_DEFAULT);
  if (g < 0) return out;
  H5G_info_t info{};
  if (H5Gget_info(g, &info) < 0) {
    H5Gclose(g);
    throw InputError(path_ + ": cannot list the group " + group);
  }
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    const ssize_t len = H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
    if (len <= 0) continue;
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, name.data(), name.size(), H5P_DEFAULT);
    name.resize(static_cast<std::size_t>(len));
    out.push_back(name);
  }
  H5Gclose(g);
  return out;
}

Array Reader::read(const std::string& dataset) const {
  if (!exists(dataset)) throw InputError(path_ + ": no dataset " + dataset);
  hid_t d = H5Dopen2(impl_->file, dataset.c_str(), H5P_DEFAULT);
  if (d < 0) throw InputError(path_ + ": " + dataset + " is not a dataset");
  hid_t t = H5Dget_type(d);
  const H5T_class_t cls = H5Tget_class(t);
  H5Tclose(t);
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) {
    H5Dclose(d);
    throw InputError(path_ + ": " + dataset + " is not numeric");
  }
  hid_t s = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(s);
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(s, dims.data(), nullptr);
  H5Sclose(s);
  Array a;
  std::size_t n = 1;
  for (hsize_t x : dims) {
    a.shape.push_back(static_cast<std::size_t>(x));
    n *= static_cast<std::size_t>(x);
  }
  a.values.resize(n);
  if (n > 0 && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.values.data()) < 0) {
    H5Dclose(d);
    throw InputError(path_ + ": cannot read " + dataset);
  }
  H5Dclose(d);
  return a;
}

std::optional<double> Reader::attr(const std::string& object, const std::string& name) const {
  if (!exists(object)) return std::nullopt;
  hid_t o = H5Oopen(impl_->file, object.c_str(), H5P_DEFAULT);
  if (o < 0) return std::nullopt;
  std::optional<double> out;
  if (H5Aexists(o, name.c_str()) > 0) {
    hid_t a = H5Aopen(o, name.c_str(), H5P_DEFAULT);
    hid_t t = H5Aget_type(a);
    const H5T_class_t cls = H5Tget_class(t);
    H5Tclose(t);
    hid_t s = H5Aget_space(a);
    const hssize_t points = H5Sget_simple_extent_npoints(s);
    H5Sclose(s);
    double v = 0;
    const bool ok = (cls == H5T_INTEGER || cls == H5T_FLOAT) && points == 1 && H5Aread(a, H5T_NATIVE_DOUBLE, &v) >= 0;
    H5Aclose(a);
    H5Oclose(o);
    if (!ok) throw InputError(path_ + ": attribute " + object + "@" + name + " is not a number");
    return v;
  }
  H5Oclose(o);
  return out;
}

double Reader::require_attr(const std::string& object, const std::string& name) const {
  const auto v = attr(object, name);
  if (!v) throw InputError(path_ + ": " + object + " lacks the attribute " + name);
  return *v;
}

}  // namespace demlab::h5
