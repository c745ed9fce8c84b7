// Small helpers over the HDF5 C API for the shard writer and reader: handles that close
// themselves, HDF5 errors turned into messages instead of being printed, typed attributes.
//
// HDF5 (Debian's serial build, thread-safe: one global lock) keeps an error stack per thread and
// prints it to stderr by default. H5Quiet turns the printing off for the calling thread while it
// lives, and hdf5_error_text() reads what went wrong, so the caller can throw an Error that names
// the shard and the sample.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

#include "dataset/shard_format.h"

namespace transteleop {

// Owns an HDF5 identifier and closes it with the matching H5?close.
class H5Id {
 public:
  using Closer = herr_t (*)(hid_t);
  H5Id() = default;
  H5Id(hid_t id, Closer close) : id_(id), close_(close) {}
  ~H5Id() { reset(); }
  H5Id(H5Id&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  H5Id& operator=(H5Id&& other) noexcept;
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();  // closes now (errors of the close are ignored: use close_checked to see them)
  herr_t close_checked();

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

// While alive, HDF5 does not print its error stack for this thread (restored afterwards).
class H5Quiet {
 public:
  H5Quiet();
  ~H5Quiet();
  H5Quiet(const H5Quiet&) = delete;
  H5Quiet& operator=(const H5Quiet&) = delete;

 private:
  H5E_auto2_t old_func_ = nullptr;
  void* old_data_ = nullptr;
};

// The descriptions on this thread's HDF5 error stack, innermost first, joined by "; " (e.g.
// "H5Z_fletcher32: data error detected by Fletcher32 checksum; ..."), or "" when it is empty.
std::string hdf5_error_text();

// Throws Error("<what>: <hdf5_error_text()>") when `status` < 0; returns it otherwise.
hid_t h5_check(hid_t status, const std::string& what);

// File (little-endian) and memory types for a shard element type. The fixed-string type is
// created per call and owned by the returned handle; the others are HDF5's predefined types
// (their handle does not close them).
H5Id h5_file_type(ShardElementType type);
H5Id h5_memory_type(ShardElementType type);

// Attributes on a file, group or dataset. Strings are variable-length UTF-8 (h5py gives str).
void write_string_attribute(hid_t object, const char* name, const std::string& value);
void write_int_attribute(hid_t object, const char* name, int64_t value);
void write_string_list_attribute(hid_t object, const char* name,
                                 const std::vector<std::string>& values);
// Return false when the attribute is missing or of another kind; throw nothing.
bool read_string_attribute(hid_t object, const char* name, std::string* value);
bool read_int_attribute(hid_t object, const char* name, int64_t* value);

}  // namespace transteleop
