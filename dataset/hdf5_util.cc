#include "dataset/hdf5_util.h"

#include <cstdlib>

#include "core/error.h"

namespace transteleop {

H5Id& H5Id::operator=(H5Id&& other) noexcept {
  if (this != &other) {
    reset();
    id_ = other.id_;
    close_ = other.close_;
    other.id_ = -1;
  }
  return *this;
}

void H5Id::reset() {
  if (id_ >= 0 && close_ != nullptr) {
    H5Quiet quiet;
    close_(id_);
  }
  id_ = -1;
}

herr_t H5Id::close_checked() {
  herr_t status = 0;
  if (id_ >= 0 && close_ != nullptr) status = close_(id_);
  id_ = -1;
  return status;
}

H5Quiet::H5Quiet() {
  H5Eget_auto2(H5E_DEFAULT, &old_func_, &old_data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

H5Quiet::~H5Quiet() { H5Eset_auto2(H5E_DEFAULT, old_func_, old_data_); }

namespace {

struct WalkState {
  std::string text;
  int records = 0;
};

herr_t collect_error(unsigned, const H5E_error2_t* error, void* data) {
  auto* state = static_cast<WalkState*>(data);
  if (state->records >= 3) return 0;  // the innermost few say what happened; the rest is the path
  std::string line;
  if (error->func_name != nullptr) line = str(error->func_name, ": ");
  if (error->desc != nullptr && *error->desc != '\0') {
    line += error->desc;
  } else {
    char minor[128] = {0};
    H5Eget_msg(error->min_num, nullptr, minor, sizeof(minor));
    line += minor;
  }
  if (!state->text.empty()) state->text += "; ";
  state->text += line;
  ++state->records;
  return 0;
}

}  // namespace

std::string hdf5_error_text() {
  WalkState state;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect_error, &state);
  return state.text.empty() ? std::string("unknown HDF5 error") : state.text;
}

hid_t h5_check(hid_t status, const std::string& what) {
  if (status < 0) throw Error(str(what, ": ", hdf5_error_text()));
  return status;
}

namespace {

herr_t no_close(hid_t) { return 0; }

H5Id string_type() {
  H5Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), kPairFrameNameBytes);
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  return type;
}

}  // namespace

H5Id h5_file_type(ShardElementType type) {
  switch (type) {
    case ShardElementType::kFloat32: return H5Id(H5T_IEEE_F32LE, no_close);
    case ShardElementType::kFloat64: return H5Id(H5T_IEEE_F64LE, no_close);
    case ShardElementType::kUint8: return H5Id(H5T_STD_U8LE, no_close);
    case ShardElementType::kUint32: return H5Id(H5T_STD_U32LE, no_close);
    case ShardElementType::kUint64: return H5Id(H5T_STD_U64LE, no_close);
    case ShardElementType::kFixedString: return string_type();
  }
  TT_CHECK(false, "unknown element type");
}

H5Id h5_memory_type(ShardElementType type) {
  switch (type) {
    case ShardElementType::kFloat32: return H5Id(H5T_NATIVE_FLOAT, no_close);
    case ShardElementType::kFloat64: return H5Id(H5T_NATIVE_DOUBLE, no_close);
    case ShardElementType::kUint8: return H5Id(H5T_NATIVE_UINT8, no_close);
    case ShardElementType::kUint32: return H5Id(H5T_NATIVE_UINT32, no_close);
    case ShardElementType::kUint64: return H5Id(H5T_NATIVE_UINT64, no_close);
    case ShardElementType::kFixedString: return string_type();
  }
  TT_CHECK(false, "unknown element type");
}

namespace {

H5Id vlen_string_type() {
  H5Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  return type;
}

void write_attribute(hid_t object, const char* name, hid_t type, hid_t space, const void* data) {
  if (H5Aexists(object, name) > 0) H5Adelete(object, name);
  H5Id attribute(h5_check(H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT),
                          str("create attribute '", name, "'")),
                 H5Aclose);
  h5_check(H5Awrite(attribute.get(), type, data), str("write attribute '", name, "'"));
}

}  // namespace

void write_string_attribute(hid_t object, const char* name, const std::string& value) {
  H5Id type = vlen_string_type();
  H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
  const char* text = value.c_str();
  write_attribute(object, name, type.get(), space.get(), &text);
}

void write_int_attribute(hid_t object, const char* name, int64_t value) {
  H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
  if (H5Aexists(object, name) > 0) H5Adelete(object, name);
  H5Id attribute(h5_check(H5Acreate2(object, name, H5T_STD_I64LE, space.get(), H5P_DEFAULT,
                                     H5P_DEFAULT),
                          str("create attribute '", name, "'")),
                 H5Aclose);
  h5_check(H5Awrite(attribute.get(), H5T_NATIVE_INT64, &value), str("write attribute '", name, "'"));
}

void write_string_list_attribute(hid_t object, const char* name,
                                 const std::vector<std::string>& values) {
  H5Id type = vlen_string_type();
  const hsize_t n = values.size();
  H5Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  std::vector<const char*> texts;
  for (const std::string& v : values) texts.push_back(v.c_str());
  write_attribute(object, name, type.get(), space.get(), texts.data());
}

bool read_string_attribute(hid_t object, const char* name, std::string* value) {
  H5Quiet quiet;
  if (H5Aexists(object, name) <= 0) return false;
  H5Id attribute(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  if (!attribute.valid()) return false;
  H5Id file_type(H5Aget_type(attribute.get()), H5Tclose);
  if (!file_type.valid() || H5Tget_class(file_type.get()) != H5T_STRING ||
      H5Tis_variable_str(file_type.get()) <= 0)
    return false;
  H5Id space(H5Aget_space(attribute.get()), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1) return false;
  H5Id type = vlen_string_type();
  char* text = nullptr;
  if (H5Aread(attribute.get(), type.get(), &text) < 0 || text == nullptr) return false;
  *value = text;
  H5free_memory(text);
  return true;
}

bool read_int_attribute(hid_t object, const char* name, int64_t* value) {
  H5Quiet quiet;
  if (H5Aexists(object, name) <= 0) return false;
  H5Id attribute(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  if (!attribute.valid()) return false;
  H5Id file_type(H5Aget_type(attribute.get()), H5Tclose);
  if (!file_type.valid() || H5Tget_class(file_type.get()) != H5T_INTEGER) return false;
  H5Id space(H5Aget_space(attribute.get()), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1) return false;
  return H5Aread(attribute.get(), H5T_NATIVE_INT64, value) >= 0;
}

}  // namespace transteleop
