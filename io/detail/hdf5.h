// SPDX-License-Identifier: MIT
// Private to io/: RAII handles over the HDF5 C API, error translation and the few typed
// attribute and dataset helpers the run file needs. Never included by a public header.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <hdf5.h>

namespace cratersim::io::detail {

/// A failure inside an HDF5 file: what went wrong (`reason`) and where (`object`, an HDF5 path,
/// empty for the file itself). The public functions turn it into IoError or InputError.
class Failure : public std::runtime_error {
public:
    Failure(std::string object, const std::string& reason, bool truncated = false)
        : std::runtime_error(reason), object_(std::move(object)), truncated_(truncated)
    {
    }
    const std::string& object() const { return object_; }
    /// HDF5 found the file shorter than its header says.
    bool truncated() const { return truncated_; }

private:
    std::string object_;
    bool truncated_;
};

/// The innermost message of HDF5's error stack (where the error was detected), then clears it.
/// Empty when the stack is empty.
std::string take_hdf5_error(bool* truncated = nullptr);

/// Throws Failure(object, what + ": " + HDF5's message) for a failed HDF5 call. Call it straight
/// after the failed call: every HDF5 API call clears the error stack, path_of() included, so
/// the overload taking the object (`where`) names it only after reading the stack.
[[noreturn]] void fail_hdf5(const std::string& object, const std::string& what);
[[noreturn]] void fail_hdf5(hid_t where, const std::string& what);

/// Turns off HDF5's automatic printing of its error stack for its lifetime (restored after).
/// HDF5's serial build is not thread-safe, and neither is this.
class QuietErrors {
public:
    QuietErrors();
    ~QuietErrors();
    QuietErrors(const QuietErrors&) = delete;
    QuietErrors& operator=(const QuietErrors&) = delete;

private:
    H5E_auto2_t old_func_ = nullptr;
    void* old_data_ = nullptr;
};

/// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
public:
    using Closer = herr_t (*)(hid_t);
    Handle() = default;
    Handle(hid_t id, Closer closer) : id_(id), close_(closer) {}
    ~Handle() { reset(); }
    Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
    Handle& operator=(Handle&& o) noexcept;
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;

    hid_t get() const { return id_; }
    /// Implicit, so that a handle passes straight to the C API.
    operator hid_t() const { return id_; }
    /// Closes now and reports whether HDF5 could (a file close flushes: its failure matters).
    bool close();

private:
    void reset();
    hid_t id_ = H5I_INVALID_HID;
    Closer close_ = nullptr;
};

/// Checks an identifier returned by HDF5 and wraps it; throws Failure naming `object` (or the
/// object `where`, see fail_hdf5) if negative.
Handle checked(hid_t id, Handle::Closer closer, const std::string& object, const std::string& what);
Handle checked(hid_t id, Handle::Closer closer, hid_t where, const std::string& what);

/// HDF5 path of an open object, e.g. `/grains`.
std::string path_of(hid_t object);
/// `parent_path/name` without a doubled slash at the root.
std::string child_path(hid_t parent, const std::string& name);

// Groups ------------------------------------------------------------------------------------------

/// Keeps attributes and links of the group (or, on file creation properties, the root group)
/// in its object header, under its checksums, however many there are.
void keep_in_header(hid_t group_or_file_properties, const std::string& object);

/// A new group that keeps the creation order of its attributes, and them in its header.
Handle create_group(hid_t parent, const std::string& name);
Handle open_group(hid_t parent, const std::string& name);
/// Whether `parent` has a link `name` (one level, no slashes).
bool has_child(hid_t parent, const std::string& name);
/// Number of links in a group.
std::size_t child_count(hid_t group);
/// Names of the links in a group, in name order.
std::vector<std::string> child_names(hid_t group);

// Attributes --------------------------------------------------------------------------------------

void write_attribute(hid_t object, const std::string& name, double value);
void write_attribute(hid_t object, const std::string& name, std::int64_t value);
void write_attribute(hid_t object, const std::string& name, const std::string& value);
void write_attribute(hid_t object, const std::string& name, const std::vector<double>& values);
/// Text as fixed-length NUL-padded UTF-8 (one string, or an array of them when not `scalar`).
void write_attribute(hid_t object, const std::string& name, const std::vector<std::string>& values,
                     bool scalar = false);

bool has_attribute(hid_t object, const std::string& name);
/// Attribute names in creation order where the object tracks it, else in name order.
std::vector<std::string> attribute_names(hid_t object);
/// Whether the attribute holds text (else, in a valid file, a number).
bool attribute_is_string(hid_t object, const std::string& name);

/// Typed reads; each throws Failure naming the attribute if it is missing, of another type, or
/// not a single value (the vector form reads any number of strings).
double read_double_attribute(hid_t object, const std::string& name);
std::int64_t read_int_attribute(hid_t object, const std::string& name);
std::string read_string_attribute(hid_t object, const std::string& name);
std::vector<std::string> read_string_array_attribute(hid_t object, const std::string& name);

// Datasets ----------------------------------------------------------------------------------------

/// Element types stored in datasets, with their file (little-endian) and memory types.
template <class T>
struct Element;
template <>
struct Element<double> {
    static hid_t file() { return H5T_IEEE_F64LE; }
    static hid_t memory() { return H5T_NATIVE_DOUBLE; }
};
template <>
struct Element<float> {
    static hid_t file() { return H5T_IEEE_F32LE; }
    static hid_t memory() { return H5T_NATIVE_FLOAT; }
};
template <>
struct Element<std::uint32_t> {
    static hid_t file() { return H5T_STD_U32LE; }
    static hid_t memory() { return H5T_NATIVE_UINT32; }
};
template <>
struct Element<std::uint8_t> {
    static hid_t file() { return H5T_STD_U8LE; }
    static hid_t memory() { return H5T_NATIVE_UINT8; }
};

/// Writes a dataset of shape `dims` from `data` (row-major, product(dims) elements), chunked
/// along the first dimension, compressed (shuffle + deflate) at `compression_level` 1-9 (0: not
/// compressed) and checksummed per chunk (Fletcher-32). Empty datasets are stored plain.
void write_dataset(hid_t parent, const std::string& name, hid_t file_type, hid_t memory_type, const void* data,
                   const std::vector<hsize_t>& dims, int compression_level);

template <class T>
void write_dataset(hid_t parent, const std::string& name, const T* data, const std::vector<hsize_t>& dims,
                   int compression_level)
{
    write_dataset(parent, name, Element<T>::file(), Element<T>::memory(), data, dims, compression_level);
}

/// Opens a numeric dataset; throws Failure if it is missing, does not hold numbers, or its shape
/// claims more values than its stored chunks hold (or some chunks are missing).
Handle open_numeric_dataset(hid_t parent, const std::string& name);
/// Current dimensions of a dataset.
std::vector<hsize_t> dims_of(hid_t dataset);
/// Reads a whole dataset into `out` (product of its dimensions elements), converting to T.
void read_dataset(hid_t dataset, hid_t memory_type, void* out);

template <class T>
void read_dataset(hid_t dataset, T* out)
{
    read_dataset(dataset, Element<T>::memory(), out);
}

/// CRC-32 over an object's attributes in creation order (name, type class, count, values), as
/// read back: what the writer stores beside a group whose values have no checksum of their own.
std::uint32_t attributes_checksum(hid_t object);

/// `4 x 3` for {4, 3}; `a single value` for a scalar.
std::string shape_text(const std::vector<hsize_t>& dims);

}  // namespace cratersim::io::detail
