// Thin RAII layer over the HDF5 C API (1.10, threadsafe build): an owning handle, the few typed
// reads and writes the result and table files need, and atomic replacement of a file.
// Every failure becomes std::runtime_error carrying HDF5's own innermost reason.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace io::h5 {

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer, const char* what);  // throws if id < 0
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  // Close now and throw if HDF5 reports an error (a file's close is where its data is flushed).
  void close();

 private:
  void reset() noexcept;
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Throws std::runtime_error("HDF5: <what>: <reason>") when status < 0.
void check(herr_t status, const char* what);

// Turns off HDF5's automatic error printing on this thread for its lifetime: errors are
// reported through exceptions instead. Put one at every public entry point.
class Quiet {
 public:
  Quiet();
  ~Quiet();
  Quiet(const Quiet&) = delete;
  Quiet& operator=(const Quiet&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// Truncates an existing file. user_block: bytes reserved at the start that the library skips
// (a multiple of 512, or 0), where io/file_seal.h keeps a whole-file checksum.
Handle create_file(const std::string& path, hsize_t user_block = 0);
Handle open_file(const std::string& path, bool writable = false);
// `ordered` tracks link creation order, so members() lists children in the order written.
Handle create_group(hid_t loc, const std::string& name, bool ordered = false);
Handle open_group(hid_t loc, const std::string& name);
Handle open_dataset(hid_t loc, const std::string& name);
// True when every component of the '/'-separated path exists below loc.
bool exists(hid_t loc, const std::string& path);
// Names of the links in a group (or a file's root), in creation order when tracked, else by name.
std::vector<std::string> members(hid_t loc);
std::vector<std::string> attribute_names(hid_t obj);
// H5I_GROUP, H5I_DATASET, ... of the object at loc/name.
H5I_type_t object_type(hid_t loc, const std::string& name);
// Shape of a dataset; empty for a scalar.
std::vector<hsize_t> shape(hid_t dataset);

// Numeric datasets; dims multiply to data.size() (empty dims: 1-D of data.size()).
void write(hid_t loc, const std::string& name, const std::vector<double>& data,
           std::vector<hsize_t> dims = {});
void write(hid_t loc, const std::string& name, const std::vector<std::int64_t>& data,
           std::vector<hsize_t> dims = {});
void write(hid_t loc, const std::string& name, const std::vector<std::int32_t>& data,
           std::vector<hsize_t> dims = {});
void write(hid_t loc, const std::string& name, const std::vector<std::int8_t>& data,
           std::vector<hsize_t> dims = {});
// UTF-8 variable-length strings: a scalar dataset, and a 1-D one.
void write_string(hid_t loc, const std::string& name, const std::string& s);
void write_strings(hid_t loc, const std::string& name, const std::vector<std::string>& s);

// Reads convert any numeric stored type to the requested one; dims receives the shape.
std::vector<double> read_f64(hid_t loc, const std::string& name,
                             std::vector<hsize_t>* dims = nullptr);
std::vector<std::int64_t> read_i64(hid_t loc, const std::string& name,
                                   std::vector<hsize_t>* dims = nullptr);
std::string read_string(hid_t loc, const std::string& name);
std::vector<std::string> read_strings(hid_t loc, const std::string& name);

void write_attr_f64(hid_t obj, const std::string& name, double v);
void write_attr_i64(hid_t obj, const std::string& name, std::int64_t v);
void write_attr_str(hid_t obj, const std::string& name, const std::string& v);
double read_attr_f64(hid_t obj, const std::string& name);
std::int64_t read_attr_i64(hid_t obj, const std::string& name);
std::string read_attr_str(hid_t obj, const std::string& name);
bool has_attr(hid_t obj, const std::string& name);
// The HDF5 type class (H5T_FLOAT, H5T_INTEGER, H5T_STRING, ...) of a dataset or attribute.
H5T_class_t dataset_class(hid_t dataset);
H5T_class_t attr_class(hid_t obj, const std::string& name);

}  // namespace io::h5

namespace io {

// Replaces `path` atomically: `write` fills the temporary path + ".tmp.<pid>" in the same
// directory, which is then fsync'ed and renamed over `path` (the directory is fsync'ed too).
// On any error the temporary is removed and std::runtime_error naming `path` is thrown, so
// readers see the old file or the new one, never a torn one, even after a SIGKILL.
void write_atomically(const std::string& path,
                      const std::function<void(const std::string&)>& write);

// Removes path + ".tmp.<pid>" files left by processes that no longer exist (killed mid-write).
void remove_stale_temporaries(const std::string& path);

// Whole-file readers, for tests and tools; `object` and `dataset` are absolute HDF5 paths.
std::vector<double> read_doubles(const std::string& path, const std::string& dataset,
                                 std::vector<hsize_t>* dims = nullptr);
std::vector<std::int64_t> read_int64s(const std::string& path, const std::string& dataset,
                                      std::vector<hsize_t>* dims = nullptr);
std::string read_string(const std::string& path, const std::string& dataset);
double read_attribute_double(const std::string& path, const std::string& object,
                             const std::string& name);
std::int64_t read_attribute_int(const std::string& path, const std::string& object,
                                const std::string& name);
std::string read_attribute_string(const std::string& path, const std::string& object,
                                  const std::string& name);
bool has_object(const std::string& path, const std::string& object);

}  // namespace io
