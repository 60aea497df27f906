#include "io/hdf5_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

// Result files of side-by-side runs are written concurrently; that needs HDF5's own global lock.
#ifndef H5_HAVE_THREADSAFE
#error "icedem needs a threadsafe HDF5 build (Debian's libhdf5-dev is one)"
#endif

namespace io::h5 {
namespace {

herr_t innermost_error(unsigned n, const H5E_error2_t* e, void* out) {
  if (n == 0 && e->desc) *static_cast<std::string*>(out) = e->desc;
  return 0;
}

// Must run right after the failing call: the next HDF5 call clears the error stack.
[[noreturn]] void fail(const std::string& what) {
  std::string reason;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &reason);
  throw std::runtime_error("HDF5: " + what + (reason.empty() ? "" : ": " + reason));
}

Handle scalar_space() {
  return Handle(H5Screate(H5S_SCALAR), H5Sclose, "create dataspace");
}

Handle simple_space(const std::vector<hsize_t>& dims) {
  return Handle(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                "create dataspace");
}

// Variable-length UTF-8 string type, for writing and for reading either kind of string.
Handle vlen_string_type() {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose, "copy string type");
  check(H5Tset_size(t, H5T_VARIABLE), "set string size");
  check(H5Tset_cset(t, H5T_CSET_UTF8), "set string charset");
  return t;
}

template <class T>
void write_numeric(hid_t loc, const std::string& name, const std::vector<T>& data,
                   std::vector<hsize_t> dims, hid_t file_type, hid_t mem_type) {
  if (dims.empty()) dims = {data.size()};
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  if (n != data.size())
    throw std::runtime_error("HDF5: dataset " + name + ": shape does not match " +
                             std::to_string(data.size()) + " values");
  Handle space = simple_space(dims);
  Handle d(H5Dcreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
           H5Dclose, ("create dataset " + name).c_str());
  // A zero-length dataset needs no write (and HDF5 refuses a null buffer).
  if (n > 0)
    check(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()),
          ("write dataset " + name).c_str());
}

template <class T>
std::vector<T> read_numeric(hid_t loc, const std::string& name, std::vector<hsize_t>* dims,
                            hid_t mem_type) {
  Handle d = open_dataset(loc, name);
  std::vector<hsize_t> s = shape(d);
  hsize_t n = 1;
  for (hsize_t x : s) n *= x;
  std::vector<T> out(n);
  if (n > 0)
    check(H5Dread(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
          ("read dataset " + name).c_str());
  if (dims) *dims = s;
  return out;
}

// Reads `n` strings of file type `type` (variable or fixed length) through `read(memtype, buf)`.
template <class Read>
std::vector<std::string> read_text(hid_t type, hid_t space, hsize_t n, Read read,
                                   const std::string& name) {
  if (H5Tget_class(type) != H5T_STRING) throw std::runtime_error("HDF5: " + name + " is not text");
  std::vector<std::string> out;
  out.reserve(n);
  // The file's own type as memory type: HDF5 will not convert between ASCII and UTF-8.
  Handle mem(H5Tcopy(type), H5Tclose, "copy string type");
  if (H5Tis_variable_str(type) > 0) {
    std::vector<char*> buf(n, nullptr);
    if (n > 0) check(read(mem.get(), buf.data()), ("read " + name).c_str());
    for (char* p : buf) out.emplace_back(p ? p : "");
    if (n > 0) H5Dvlen_reclaim(mem, space, H5P_DEFAULT, buf.data());
  } else {
    const size_t size = H5Tget_size(type);
    std::vector<char> buf(n * size);
    if (n > 0) check(read(mem.get(), buf.data()), ("read " + name).c_str());
    for (hsize_t i = 0; i < n; ++i) out.emplace_back(&buf[i * size], strnlen(&buf[i * size], size));
  }
  return out;
}

// H5Literate / H5Aiterate2 callback appending each name to a std::vector<std::string>.
template <class Info>
herr_t collect_name(hid_t, const char* name, const Info*, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}

Handle open_attr(hid_t obj, const std::string& name) {
  return Handle(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose,
                ("open attribute " + name).c_str());
}

void write_scalar_attr(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                       const void* value) {
  Handle space = scalar_space();
  Handle a(H5Acreate2(obj, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
           ("create attribute " + name).c_str());
  check(H5Awrite(a, mem_type, value), ("write attribute " + name).c_str());
}

template <class T>
T read_scalar_attr(hid_t obj, const std::string& name, hid_t mem_type) {
  Handle a = open_attr(obj, name);
  T v{};
  check(H5Aread(a, mem_type, &v), ("read attribute " + name).c_str());
  return v;
}

}  // namespace

Handle::Handle(hid_t id, Closer closer, const char* what) : id_(id), closer_(closer) {
  if (id < 0) fail(what);
}

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    closer_ = o.closer_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Handle::reset() noexcept {
  if (id_ >= 0 && closer_) closer_(id_);
  id_ = H5I_INVALID_HID;
}

void Handle::close() {
  if (id_ < 0) return;
  const herr_t status = closer_(id_);
  id_ = H5I_INVALID_HID;
  check(status, "close");
}

void check(herr_t status, const char* what) {
  if (status < 0) fail(what);
}

Quiet::Quiet() {
  H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}
Quiet::~Quiet() {
  H5Eset_auto2(H5E_DEFAULT, func_, data_);
}

namespace {
// SEMI close degree: closing a file with objects still open is an error, not a silent
// deferral, so a file is complete on disk when close() returns.
Handle file_access() {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "create file access list");
  check(H5Pset_fclose_degree(fapl, H5F_CLOSE_SEMI), "set close degree");
  return fapl;
}
}  // namespace

Handle create_file(const std::string& path, hsize_t user_block) {
  Handle fapl = file_access();
  Handle fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose, "create file property list");
  if (user_block) check(H5Pset_userblock(fcpl, user_block), "set the user block");
  return Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, fapl), H5Fclose,
                ("create file " + path).c_str());
}

Handle open_file(const std::string& path, bool writable) {
  Handle fapl = file_access();
  return Handle(H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, fapl), H5Fclose,
                ("open file " + path).c_str());
}

Handle create_group(hid_t loc, const std::string& name, bool ordered) {
  Handle gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "create group property list");
  if (ordered)
    check(H5Pset_link_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED),
          "track creation order");
  return Handle(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), H5Gclose,
                ("create group " + name).c_str());
}

Handle open_group(hid_t loc, const std::string& name) {
  return Handle(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), H5Gclose, ("open group " + name).c_str());
}

Handle open_dataset(hid_t loc, const std::string& name) {
  return Handle(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose,
                ("open dataset " + name).c_str());
}

bool exists(hid_t loc, const std::string& path) {
  // H5Lexists fails rather than answering when an intermediate group is missing.
  for (size_t end = path.find('/', 1);; end = path.find('/', end + 1)) {
    const std::string prefix = path.substr(0, end);
    if (!prefix.empty() && prefix != "/" && H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0)
      return false;
    if (end == std::string::npos) return true;
  }
}

std::vector<std::string> members(hid_t loc) {
  // Through ".", so a file identifier works as its root group.
  Handle group = open_group(loc, ".");
  Handle gcpl(H5Gget_create_plist(group), H5Pclose, "get group property list");
  unsigned order = 0;
  check(H5Pget_link_creation_order(gcpl, &order), "get creation order");
  const H5_index_t index = (order & H5P_CRT_ORDER_INDEXED) ? H5_INDEX_CRT_ORDER : H5_INDEX_NAME;
  std::vector<std::string> names;
  check(H5Literate(group, index, H5_ITER_INC, nullptr, collect_name<H5L_info_t>, &names),
        "list group");
  return names;
}

std::vector<std::string> attribute_names(hid_t obj) {
  std::vector<std::string> names;
  check(H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_name<H5A_info_t>, &names),
        "list attributes");
  return names;
}

H5I_type_t object_type(hid_t loc, const std::string& name) {
  Handle obj(H5Oopen(loc, name.c_str(), H5P_DEFAULT), H5Oclose, ("open object " + name).c_str());
  return H5Iget_type(obj);
}

std::vector<hsize_t> shape(hid_t dataset) {
  Handle space(H5Dget_space(dataset), H5Sclose, "get dataspace");
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) fail("get rank");
  std::vector<hsize_t> dims(rank);
  if (rank > 0) check(H5Sget_simple_extent_dims(space, dims.data(), nullptr), "get dims");
  return dims;
}

void write(hid_t loc, const std::string& name, const std::vector<double>& data,
           std::vector<hsize_t> dims) {
  write_numeric(loc, name, data, std::move(dims), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE);
}
void write(hid_t loc, const std::string& name, const std::vector<std::int64_t>& data,
           std::vector<hsize_t> dims) {
  write_numeric(loc, name, data, std::move(dims), H5T_STD_I64LE, H5T_NATIVE_INT64);
}
void write(hid_t loc, const std::string& name, const std::vector<std::int32_t>& data,
           std::vector<hsize_t> dims) {
  write_numeric(loc, name, data, std::move(dims), H5T_STD_I32LE, H5T_NATIVE_INT32);
}
void write(hid_t loc, const std::string& name, const std::vector<std::int8_t>& data,
           std::vector<hsize_t> dims) {
  write_numeric(loc, name, data, std::move(dims), H5T_STD_I8LE, H5T_NATIVE_INT8);
}

void write_string(hid_t loc, const std::string& name, const std::string& s) {
  Handle type = vlen_string_type();
  Handle space = scalar_space();
  Handle d(H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
           H5Dclose, ("create dataset " + name).c_str());
  const char* p = s.c_str();
  check(H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), ("write dataset " + name).c_str());
}

void write_strings(hid_t loc, const std::string& name, const std::vector<std::string>& s) {
  Handle type = vlen_string_type();
  Handle space = simple_space({s.size()});
  Handle d(H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
           H5Dclose, ("create dataset " + name).c_str());
  std::vector<const char*> p;
  p.reserve(s.size());
  for (const std::string& x : s) p.push_back(x.c_str());
  if (!p.empty())
    check(H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()),
          ("write dataset " + name).c_str());
}

std::vector<double> read_f64(hid_t loc, const std::string& name, std::vector<hsize_t>* dims) {
  return read_numeric<double>(loc, name, dims, H5T_NATIVE_DOUBLE);
}
std::vector<std::int64_t> read_i64(hid_t loc, const std::string& name, std::vector<hsize_t>* dims) {
  return read_numeric<std::int64_t>(loc, name, dims, H5T_NATIVE_INT64);
}

std::vector<std::string> read_strings(hid_t loc, const std::string& name) {
  Handle d = open_dataset(loc, name);
  Handle type(H5Dget_type(d), H5Tclose, "get type");
  Handle space(H5Dget_space(d), H5Sclose, "get dataspace");
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) fail("count " + name);
  auto read = [&](hid_t mem, void* buf) {
    return H5Dread(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
  };
  return read_text(type, space, static_cast<hsize_t>(n), read, name);
}

std::string read_string(hid_t loc, const std::string& name) {
  std::vector<std::string> s = read_strings(loc, name);
  if (s.size() != 1) throw std::runtime_error("HDF5: " + name + " is not a single string");
  return s[0];
}

void write_attr_f64(hid_t obj, const std::string& name, double v) {
  write_scalar_attr(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v);
}
void write_attr_i64(hid_t obj, const std::string& name, std::int64_t v) {
  write_scalar_attr(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v);
}
void write_attr_str(hid_t obj, const std::string& name, const std::string& v) {
  Handle type = vlen_string_type();
  const char* p = v.c_str();
  write_scalar_attr(obj, name, type, type, &p);
}

double read_attr_f64(hid_t obj, const std::string& name) {
  return read_scalar_attr<double>(obj, name, H5T_NATIVE_DOUBLE);
}
std::int64_t read_attr_i64(hid_t obj, const std::string& name) {
  return read_scalar_attr<std::int64_t>(obj, name, H5T_NATIVE_INT64);
}
std::string read_attr_str(hid_t obj, const std::string& name) {
  Handle a = open_attr(obj, name);
  Handle type(H5Aget_type(a), H5Tclose, "get type");
  Handle space(H5Aget_space(a), H5Sclose, "get dataspace");
  auto read = [&](hid_t mem, void* buf) { return H5Aread(a, mem, buf); };
  std::vector<std::string> s = read_text(type, space, 1, read, "attribute " + name);
  return s[0];
}

bool has_attr(hid_t obj, const std::string& name) {
  const htri_t r = H5Aexists(obj, name.c_str());
  if (r < 0) fail("query attribute " + name);
  return r > 0;
}

H5T_class_t dataset_class(hid_t dataset) {
  Handle type(H5Dget_type(dataset), H5Tclose, "get type");
  return H5Tget_class(type);
}

H5T_class_t attr_class(hid_t obj, const std::string& name) {
  Handle a = open_attr(obj, name);
  Handle type(H5Aget_type(a), H5Tclose, "get type");
  return H5Tget_class(type);
}

}  // namespace io::h5

namespace io {
namespace {

std::string temporary_name(const std::string& path) {
  return path + ".tmp." + std::to_string(::getpid());
}

void fsync_path(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "open " + path);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw std::system_error(err, std::generic_category(), "fsync " + path);
}

std::string directory_of(const std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  return dir.empty() ? "." : dir.string();
}

}  // namespace

void write_atomically(const std::string& path,
                      const std::function<void(const std::string&)>& write) {
  const std::string tmp = temporary_name(path);
  try {
    write(tmp);
    fsync_path(tmp, O_RDONLY);
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
      throw std::system_error(errno, std::generic_category(), "rename " + tmp);
  } catch (const std::exception& e) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot write " + path + ": " + e.what());
  }
  // Makes the rename itself durable; the new file is complete either way, so a failure here
  // (rare, and not a torn file) is not reported.
  try {
    fsync_path(directory_of(path), O_RDONLY | O_DIRECTORY);
  } catch (const std::exception&) {
  }
}

void remove_stale_temporaries(const std::string& path) {
  namespace fs = std::filesystem;
  const std::string prefix = fs::path(path).filename().string() + ".tmp.";
  std::error_code ec;
  std::error_code rm;
  for (fs::directory_iterator it(directory_of(path), ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string pid = name.substr(prefix.size());
    if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos)
      continue;
    // Only a temporary whose writer is gone is stale; a live writer may rename it any moment.
    if (::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH)
      fs::remove(it->path(), rm);
  }
}

namespace {

// Opens `path` read-only and runs `f(file)` with HDF5 errors as exceptions naming the path.
template <class F>
auto with_file(const std::string& path, F f) {
  h5::Quiet quiet;
  try {
    h5::Handle file = h5::open_file(path);
    return f(file.get());
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

h5::Handle open_object(hid_t file, const std::string& object) {
  return h5::Handle(H5Oopen(file, object.c_str(), H5P_DEFAULT), H5Oclose,
                    ("open object " + object).c_str());
}

}  // namespace

std::vector<double> read_doubles(const std::string& path, const std::string& dataset,
                                 std::vector<hsize_t>* dims) {
  return with_file(path, [&](hid_t f) { return h5::read_f64(f, dataset, dims); });
}
std::vector<std::int64_t> read_int64s(const std::string& path, const std::string& dataset,
                                      std::vector<hsize_t>* dims) {
  return with_file(path, [&](hid_t f) { return h5::read_i64(f, dataset, dims); });
}
std::string read_string(const std::string& path, const std::string& dataset) {
  return with_file(path, [&](hid_t f) { return h5::read_string(f, dataset); });
}
double read_attribute_double(const std::string& path, const std::string& object,
                             const std::string& name) {
  return with_file(path, [&](hid_t f) { return h5::read_attr_f64(open_object(f, object), name); });
}
std::int64_t read_attribute_int(const std::string& path, const std::string& object,
                                const std::string& name) {
  return with_file(path, [&](hid_t f) { return h5::read_attr_i64(open_object(f, object), name); });
}
std::string read_attribute_string(const std::string& path, const std::string& object,
                                  const std::string& name) {
  return with_file(path, [&](hid_t f) { return h5::read_attr_str(open_object(f, object), name); });
}
bool has_object(const std::string& path, const std::string& object) {
  return with_file(path, [&](hid_t f) { return h5::exists(f, object); });
}

}  // namespace io
