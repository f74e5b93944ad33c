#include "h5/results_file.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <hdf5.h>

#include "h5/links.hpp"

namespace demlab::h5 {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": HDF5: " + what);
}

// Creates the missing groups of a path like "/a/b/c" (the last component included when `last`).
hid_t lcpl() {
  hid_t p = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(p, 1);
  return p;
}

}  // namespace

struct ResultsFile::Impl {
  hid_t file = -1;
  std::string path;

  bool link_exists(const std::string& name) const { return detail::link_exists(file, name); }
  hid_t open_or_create_group(const std::string& name) {
    if (name == "/") return H5Gopen2(file, "/", H5P_DEFAULT);
    if (link_exists(name)) return H5Oopen(file, name.c_str(), H5P_DEFAULT);
    hid_t p = lcpl();
    hid_t g = H5Gcreate2(file, name.c_str(), p, H5P_DEFAULT, H5P_DEFAULT);
    H5Pclose(p);
    if (g < 0) fail(path, "cannot create group " + name);
    return g;
  }
  void write_attr(const std::string& object, const std::string& name, hid_t type, const void* value, hid_t space) {
    hid_t o = open_or_create_group(object);
    if (H5Aexists(o, name.c_str()) > 0) H5Adelete(o, name.c_str());
    hid_t a = H5Acreate2(o, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0 || H5Awrite(a, type, value) < 0) fail(path, "cannot write attribute " + object + "@" + name);
    H5Aclose(a);
    H5Oclose(o);
  }
  void write_nd(const std::string& name, hid_t type, const void* data, long long rows, int cols, bool compress) {
    if (link_exists(name)) H5Ldelete(file, name.c_str(), H5P_DEFAULT);
    const int rank = cols > 1 ? 2 : 1;
    hsize_t dims[2] = {static_cast<hsize_t>(rows), static_cast<hsize_t>(cols)};
    hid_t space = H5Screate_simple(rank, dims, nullptr);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (rows > 0) {
      // one chunk per frame up to ~1 MB (ecosystem.md §5)
      const hsize_t per_row = static_cast<hsize_t>(cols) * H5Tget_size(type);
      hsize_t chunk_rows = std::max<hsize_t>(1, std::min<hsize_t>(static_cast<hsize_t>(rows), (1u << 20) / per_row));
      hsize_t chunk[2] = {chunk_rows, static_cast<hsize_t>(cols)};
      H5Pset_chunk(dcpl, rank, chunk);
      if (compress) {
        H5Pset_shuffle(dcpl);
        H5Pset_deflate(dcpl, 1);
      }
    }
    hid_t p = lcpl();
    hid_t d = H5Dcreate2(file, name.c_str(), type, space, p, dcpl, H5P_DEFAULT);
    H5Pclose(p);
    if (d < 0) fail(path, "cannot create dataset " + name);
    if (rows > 0 && H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) fail(path, "cannot write dataset " + name);
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(space);
  }
};

ResultsFile::ResultsFile(const std::string& path, Mode mode) : impl_(std::make_unique<Impl>()), path_(path) {
  impl_->path = path;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by the exceptions below
  if (mode == Mode::kCreate) {
    impl_->file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (impl_->file < 0) fail(path, "cannot create the file");
  } else {
    impl_->file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    if (impl_->file < 0) fail(path, "cannot open the file for appending (not an HDF5 file, or damaged)");
  }
}

ResultsFile::~ResultsFile() {
  if (impl_ && impl_->file >= 0) H5Fclose(impl_->file);
}

void ResultsFile::write_text(const std::string& name, const std::string& text) {
  if (impl_->link_exists(name)) H5Ldelete(impl_->file, name.c_str(), H5P_DEFAULT);
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, std::max<std::size_t>(1, text.size()));
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t p = lcpl();
  hid_t d = H5Dcreate2(impl_->file, name.c_str(), t, space, p, H5P_DEFAULT, H5P_DEFAULT);
  H5Pclose(p);
  if (d < 0 || H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.empty() ? "" : text.data()) < 0)
    fail(path_, "cannot write " + name);
  H5Dclose(d);
  H5Sclose(space);
  H5Tclose(t);
}

void ResultsFile::set_attr(const std::string& object, const std::string& name, const std::string& value) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, std::max<std::size_t>(1, value.size()));
  hid_t space = H5Screate(H5S_SCALAR);
  impl_->write_attr(object, name, t, value.empty() ? "" : value.data(), space);
  H5Sclose(space);
  H5Tclose(t);
}

void ResultsFile::set_attr(const std::string& object, const std::string& name, double value) {
  hid_t space = H5Screate(H5S_SCALAR);
  impl_->write_attr(object, name, H5T_NATIVE_DOUBLE, &value, space);
  H5Sclose(space);
}

void ResultsFile::set_attr(const std::string& object, const std::string& name, long long value) {
  hid_t space = H5Screate(H5S_SCALAR);
  impl_->write_attr(object, name, H5T_NATIVE_LLONG, &value, space);
  H5Sclose(space);
}

void ResultsFile::append_row(const std::string& table, const std::vector<std::pair<std::string, double>>& row) {
  for (const auto& [col, v] : row) {
    const std::string name = table + "/" + col;
    hid_t d;
    if (!impl_->link_exists(name)) {
      hsize_t dims[1] = {0}, maxd[1] = {H5S_UNLIMITED}, chunk[1] = {256};
      hid_t space = H5Screate_simple(1, dims, maxd);
      hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
      H5Pset_chunk(dcpl, 1, chunk);
      hid_t p = lcpl();
      d = H5Dcreate2(impl_->file, name.c_str(), H5T_NATIVE_DOUBLE, space, p, dcpl, H5P_DEFAULT);
      H5Pclose(p);
      H5Pclose(dcpl);
      H5Sclose(space);
    } else {
      d = H5Dopen2(impl_->file, name.c_str(), H5P_DEFAULT);
    }
    if (d < 0) fail(path_, "cannot open column " + name);
    hid_t fs = H5Dget_space(d);
    hsize_t n[1];
    H5Sget_simple_extent_dims(fs, n, nullptr);
    H5Sclose(fs);
    hsize_t nn[1] = {n[0] + 1}, start[1] = {n[0]}, one[1] = {1};
    H5Dset_extent(d, nn);
    fs = H5Dget_space(d);
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, one, nullptr);
    hid_t ms = H5Screate_simple(1, one, nullptr);
    if (H5Dwrite(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, &v) < 0) fail(path_, "cannot append to " + name);
    H5Sclose(ms);
    H5Sclose(fs);
    H5Dclose(d);
  }
}

long long ResultsFile::table_rows(const std::string& table) {
  long long rows = 0;
  for (const auto& col : members(table)) {
    hid_t d = H5Dopen2(impl_->file, (table + "/" + col).c_str(), H5P_DEFAULT);
    if (d < 0) continue;
    hid_t fs = H5Dget_space(d);
    hsize_t n[1] = {0};
    H5Sget_simple_extent_dims(fs, n, nullptr);
    H5Sclose(fs);
    H5Dclose(d);
    rows = std::max<long long>(rows, static_cast<long long>(n[0]));
  }
  return rows;
}

void ResultsFile::truncate_table(const std::string& table, long long rows) {
  for (const auto& col : members(table)) {
    hid_t d = H5Dopen2(impl_->file, (table + "/" + col).c_str(), H5P_DEFAULT);
    if (d < 0) continue;
    hsize_t n[1] = {static_cast<hsize_t>(rows)};
    hid_t fs = H5Dget_space(d);
    hsize_t cur[1] = {0};
    H5Sget_simple_extent_dims(fs, cur, nullptr);
    H5Sclose(fs);
    if (cur[0] > n[0]) H5Dset_extent(d, n);
    H5Dclose(d);
  }
}

void ResultsFile::write_array(const std::string& name, const double* data, long long rows, int cols, bool compress) {
  impl_->write_nd(name, H5T_NATIVE_DOUBLE, data, rows, cols, compress);
}

void ResultsFile::write_array(const std::string& name, const std::int32_t* data, long long rows, int cols, bool compress) {
  impl_->write_nd(name, H5T_NATIVE_INT32, data, rows, cols, compress);
}

bool ResultsFile::exists(const std::string& name) { return impl_->link_exists(name); }

void ResultsFile::remove(const std::string& name) {
  if (impl_->link_exists(name)) H5Ldelete(impl_->file, name.c_str(), H5P_DEFAULT);
}

std::vector<std::string> ResultsFile::members(const std::string& group) {
  std::vector<std::string> out;
  if (!impl_->link_exists(group)) return out;
  hid_t g = H5Gopen2(impl_->file, group.c_str(), H5P_DEFAULT);
  if (g < 0) return out;
  H5G_info_t info;
  H5Gget_info(g, &info);
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    char buf[512];
    const ssize_t len = H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, buf, sizeof buf, H5P_DEFAULT);
    if (len > 0) out.emplace_back(buf, static_cast<std::size_t>(std::min<ssize_t>(len, sizeof buf - 1)));
  }
  H5Gclose(g);
  return out;
}

void ResultsFile::flush() {
  if (H5Fflush(impl_->file, H5F_SCOPE_GLOBAL) < 0) fail(path_, "flush failed");
}

void write_xdmf(const std::string& xmf_path, const std::string& h5_name, const std::vector<XdmfFrame>& frames) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"3.0\">\n <Domain>\n";
  auto item = [&](const std::string& path, long long rows, int cols, const char* type, int prec) {
    std::ostringstream s;
    s << "<DataItem Dimensions=\"" << rows;
    if (cols > 1) s << " " << cols;
    s << "\" NumberType=\"" << type << "\" Precision=\"" << prec << "\" Format=\"HDF\">" << h5_name << ":" << path
      << "</DataItem>";
    return s.str();
  };
  for (const char* kind : {"particles", "contacts"}) {
    const bool particles = std::string(kind) == "particles";
    x << "  <Grid Name=\"" << kind << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const auto& f : frames) {
      if (!particles && f.contacts == 0) continue;
      x << "   <Grid Name=\"" << kind << "\" GridType=\"Uniform\">\n    <Time Value=\"" << f.time << "\"/>\n";
      const std::string g = f.group;
      if (particles) {
        x << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << f.particles << "\"/>\n";
        x << "    <Geometry GeometryType=\"XYZ\">" << item(g + "/position", f.particles, 3, "Float", 8) << "</Geometry>\n";
        x << "    <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">" << item(g + "/radius", f.particles, 1, "Float", 8) << "</Attribute>\n";
        x << "    <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">" << item(g + "/id", f.particles, 1, "Int", 4) << "</Attribute>\n";
        x << "    <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">" << item(g + "/velocity", f.particles, 3, "Float", 8) << "</Attribute>\n";
        x << "    <Attribute Name=\"displacement\" AttributeType=\"Vector\" Center=\"Node\">" << item(g + "/displacement", f.particles, 3, "Float", 8) << "</Attribute>\n";
      } else {
        // grain-grain contacts as 2-node polylines between the particle centres (ParaView: Tube filter)
        x << "    <Topology TopologyType=\"Polyline\" NodesPerElement=\"2\" NumberOfElements=\"" << f.contacts << "\">"
          << item(g + "/contacts/pairs", f.contacts, 2, "Int", 4) << "</Topology>\n";
        x << "    <Geometry GeometryType=\"XYZ\">" << item(g + "/position", f.particles, 3, "Float", 8) << "</Geometry>\n";
        x << "    <Attribute Name=\"normal_force\" AttributeType=\"Scalar\" Center=\"Cell\">"
          << item(g + "/contacts/pair_normal_force", f.contacts, 1, "Float", 8) << "</Attribute>\n";
      }
      x << "   </Grid>\n";
    }
    x << "  </Grid>\n";
  }
  x << " </Domain>\n</Xdmf>\n";
  const std::string tmp = xmf_path + ".tmp";
  {
    std::ofstream f(tmp);
    f << x.str();
    if (!f) throw std::runtime_error(xmf_path + ": cannot write the XDMF sidecar");
  }
  std::filesystem::rename(tmp, xmf_path);
}

}  // namespace demlab::h5
