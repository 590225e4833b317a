// SPDX-License-Identifier: MIT
// RAII handles, error translation and typed attribute/dataset helpers over the HDF5 C API.
#include "io/detail/hdf5.h"

#include <algorithm>
#include <cstdint>

#include <zlib.h>

namespace cratersim::io::detail {

// Errors ------------------------------------------------------------------------------------------

namespace {

struct ErrorWalk {
    std::string innermost;
    bool found = false;
    bool truncated = false;
};

herr_t collect_error(unsigned /*n*/, const H5E_error2_t* e, void* data)
{
    auto* walk = static_cast<ErrorWalk*>(data);
    // Walking upwards, the first record is where HDF5 detected the error: the most specific.
    if (!walk->found && e->desc && *e->desc) {
        walk->innermost = e->desc;
        walk->found = true;
    }
    if (e->min_num == H5E_TRUNCATED) walk->truncated = true;
    return 0;
}

}  // namespace

std::string take_hdf5_error(bool* truncated)
{
    ErrorWalk walk;
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect_error, &walk);
    H5Eclear2(H5E_DEFAULT);
    if (truncated) *truncated = walk.truncated;
    return walk.innermost;
}

void fail_hdf5(const std::string& object, const std::string& what)
{
    bool truncated = false;
    const std::string hdf5 = take_hdf5_error(&truncated);
    throw Failure(object, hdf5.empty() ? what : what + ": " + hdf5, truncated);
}

void fail_hdf5(hid_t where, const std::string& what)
{
    bool truncated = false;
    const std::string hdf5 = take_hdf5_error(&truncated);  // before path_of: any API call clears the stack
    throw Failure(path_of(where), hdf5.empty() ? what : what + ": " + hdf5, truncated);
}

QuietErrors::QuietErrors()
{
    // Before HDF5's first use: no clean-up at exit. After a failed open of a corrupt file HDF5
    // 1.10 keeps internal objects it cannot free, and its exit handler then prints "infinite
    // loop closing library" on stderr; every file we write is closed (and flushed) explicitly.
    static const bool no_atexit = [] {
        H5dont_atexit();
        return true;
    }();
    (void)no_atexit;
    H5Eget_auto2(H5E_DEFAULT, &old_func_, &old_data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

QuietErrors::~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, old_func_, old_data_); }

// Handles -----------------------------------------------------------------------------------------

Handle& Handle::operator=(Handle&& o) noexcept
{
    if (this != &o) {
        reset();
        id_ = o.id_;
        close_ = o.close_;
        o.id_ = H5I_INVALID_HID;
    }
    return *this;
}

void Handle::reset()
{
    if (id_ >= 0 && close_) close_(id_);
    id_ = H5I_INVALID_HID;
}

bool Handle::close()
{
    if (id_ < 0 || !close_) return true;
    const herr_t status = close_(id_);
    id_ = H5I_INVALID_HID;
    return status >= 0;
}

Handle checked(hid_t id, Handle::Closer closer, const std::string& object, const std::string& what)
{
    if (id < 0) fail_hdf5(object, what);
    return Handle(id, closer);
}

Handle checked(hid_t id, Handle::Closer closer, hid_t where, const std::string& what)
{
    if (id < 0) fail_hdf5(where, what);
    return Handle(id, closer);
}

std::string path_of(hid_t object)
{
    const ssize_t n = H5Iget_name(object, nullptr, 0);
    if (n <= 0) return "?";
    std::string name(static_cast<std::size_t>(n) + 1, '\0');
    H5Iget_name(object, name.data(), name.size());
    name.resize(static_cast<std::size_t>(n));
    return name;
}

std::string child_path(hid_t parent, const std::string& name)
{
    const std::string p = path_of(parent);
    return (p == "/" ? "" : p) + "/" + name;
}

// Groups ------------------------------------------------------------------------------------------

void keep_in_header(hid_t group_or_file_properties, const std::string& object)
{
    // Compact storage only: attributes and links stay in the object header, whose chunks carry a
    // checksum (format 1.8), rather than move to a fractal heap (unchecked direct blocks) when a
    // group holds more than 8.
    if (H5Pset_attr_phase_change(group_or_file_properties, 65535, 0) < 0 ||
        H5Pset_link_phase_change(group_or_file_properties, 65535, 0) < 0)
        fail_hdf5(object, "cannot set compact storage");
}

Handle create_group(hid_t parent, const std::string& name)
{
    const std::string object = child_path(parent, name);
    Handle gcpl = checked(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, object, "cannot create group properties");
    if (H5Pset_attr_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED) < 0)
        fail_hdf5(object, "cannot track attribute order");
    keep_in_header(gcpl, object);
    return checked(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), H5Gclose, object,
                   "cannot create group");
}

Handle open_group(hid_t parent, const std::string& name)
{
    const std::string object = child_path(parent, name);
    if (!has_child(parent, name)) throw Failure(object, "missing group");
    return checked(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose, object, "cannot open group");
}

bool has_child(hid_t parent, const std::string& name)
{
    const htri_t exists = H5Lexists(parent, name.c_str(), H5P_DEFAULT);
    if (exists < 0) fail_hdf5(parent, "cannot look up " + name);
    return exists > 0;
}

std::size_t child_count(hid_t group)
{
    H5G_info_t info;
    if (H5Gget_info(group, &info) < 0) fail_hdf5(group, "cannot list group");
    return static_cast<std::size_t>(info.nlinks);
}

std::vector<std::string> child_names(hid_t group)
{
    std::vector<std::string> names;
    const std::size_t n = child_count(group);
    for (std::size_t i = 0; i < n; ++i) {
        const ssize_t len = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
        if (len < 0) fail_hdf5(group, "cannot list group");
        std::string name(static_cast<std::size_t>(len), '\0');
        if (H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size() + 1, H5P_DEFAULT) <
            0)
            fail_hdf5(group, "cannot list group");
        names.push_back(name);
    }
    return names;
}

// Attributes --------------------------------------------------------------------------------------

namespace {

std::string attribute_text(const std::string& name) { return "attribute " + name; }

Handle scalar_space(const std::string& object)
{
    return checked(H5Screate(H5S_SCALAR), H5Sclose, object, "cannot create dataspace");
}

Handle vector_space(hsize_t n, const std::string& object)
{
    return checked(H5Screate_simple(1, &n, nullptr), H5Sclose, object, "cannot create dataspace");
}

/// Variable-length string type in character set `cset`.
Handle string_type(H5T_cset_t cset, const std::string& object)
{
    Handle type = checked(H5Tcopy(H5T_C_S1), H5Tclose, object, "cannot create string type");
    if (H5Tset_size(type, H5T_VARIABLE) < 0 || H5Tset_cset(type, cset) < 0)
        fail_hdf5(object, "cannot create string type");
    return type;
}

void write_raw_attribute(hid_t object, const std::string& name, hid_t file_type, hid_t memory_type, hid_t space,
                         const void* data, bool empty)
{
    const std::string path = path_of(object);
    Handle attribute = checked(H5Acreate2(object, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                               path, "cannot create " + attribute_text(name));
    if (!empty && H5Awrite(attribute, memory_type, data) < 0) fail_hdf5(path, "cannot write " + attribute_text(name));
}

Handle open_attribute(hid_t object, const std::string& name)
{
    if (!has_attribute(object, name)) throw Failure(path_of(object), attribute_text(name) + " is missing");
    return checked(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, object, "cannot open " + attribute_text(name));
}

/// Opens a one-value attribute of type class `a` or `b` (e.g. integer or float).
Handle open_single(hid_t object, const std::string& name, H5T_class_t a, H5T_class_t b, const char* kind)
{
    Handle attribute = open_attribute(object, name);
    Handle type = checked(H5Aget_type(attribute), H5Tclose, object, "cannot read " + attribute_text(name));
    const H5T_class_t c = H5Tget_class(type);
    if (c != a && c != b) throw Failure(path_of(object), attribute_text(name) + " is not " + kind);
    Handle space = checked(H5Aget_space(attribute), H5Sclose, object, "cannot read " + attribute_text(name));
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    if (n != 1)
        throw Failure(path_of(object), attribute_text(name) + " holds " + std::to_string(n) + " values, expected one");
    return attribute;
}

herr_t collect_name(hid_t /*object*/, const char* name, const H5A_info_t* /*info*/, void* data)
{
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
}

}  // namespace

void write_attribute(hid_t object, const std::string& name, double value)
{
    const Handle space = scalar_space(path_of(object));
    write_raw_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, space, &value, false);
}

void write_attribute(hid_t object, const std::string& name, std::int64_t value)
{
    const Handle space = scalar_space(path_of(object));
    write_raw_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, space, &value, false);
}

/// Fixed-length, NUL-padded UTF-8 of `size` bytes: stored in the attribute itself, under the
/// header's checksum. (Variable-length strings live in the global heap, which has none: a flipped
/// byte there made HDF5 1.10 read out of bounds.)
Handle fixed_string_type(std::size_t size, const std::string& object)
{
    Handle type = checked(H5Tcopy(H5T_C_S1), H5Tclose, object, "cannot create string type");
    if (H5Tset_size(type, std::max<std::size_t>(size, 1)) < 0 || H5Tset_strpad(type, H5T_STR_NULLPAD) < 0 ||
        H5Tset_cset(type, H5T_CSET_UTF8) < 0)
        fail_hdf5(object, "cannot create string type");
    return type;
}

void write_attribute(hid_t object, const std::string& name, const std::string& value)
{
    write_attribute(object, name, std::vector<std::string>{value}, true);
}

void write_attribute(hid_t object, const std::string& name, const std::vector<double>& values)
{
    const Handle space = vector_space(values.size(), path_of(object));
    write_raw_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, space, values.data(), values.empty());
}

void write_attribute(hid_t object, const std::string& name, const std::vector<std::string>& values, bool scalar)
{
    const std::string path = path_of(object);
    const Handle space = scalar ? scalar_space(path) : vector_space(values.size(), path);
    std::size_t size = 1;
    for (const auto& v : values) size = std::max(size, v.size());
    const Handle type = fixed_string_type(size, path);
    std::vector<char> buffer(values.size() * size, '\0');
    for (std::size_t i = 0; i < values.size(); ++i)
        std::copy(values[i].begin(), values[i].end(), buffer.begin() + static_cast<std::ptrdiff_t>(i * size));
    write_raw_attribute(object, name, type, type, space, buffer.data(), values.empty());
}

bool has_attribute(hid_t object, const std::string& name)
{
    const htri_t exists = H5Aexists(object, name.c_str());
    if (exists < 0) fail_hdf5(object, "cannot look up " + attribute_text(name));
    return exists > 0;
}

std::vector<std::string> attribute_names(hid_t object)
{
    std::vector<std::string> names;
    hsize_t index = 0;
    // Creation order is tracked on every group this library writes; fall back to name order for
    // groups made by other tools.
    if (H5Aiterate2(object, H5_INDEX_CRT_ORDER, H5_ITER_INC, &index, collect_name, &names) >= 0) return names;
    H5Eclear2(H5E_DEFAULT);
    names.clear();
    index = 0;
    if (H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, collect_name, &names) < 0)
        fail_hdf5(object, "cannot list attributes");
    return names;
}

bool attribute_is_string(hid_t object, const std::string& name)
{
    const Handle attribute = open_attribute(object, name);
    const Handle type = checked(H5Aget_type(attribute), H5Tclose, object, "cannot read " + attribute_text(name));
    return H5Tget_class(type) == H5T_STRING;
}

double read_double_attribute(hid_t object, const std::string& name)
{
    const Handle attribute = open_single(object, name, H5T_FLOAT, H5T_INTEGER, "a number");
    double value = 0.0;
    if (H5Aread(attribute, H5T_NATIVE_DOUBLE, &value) < 0) fail_hdf5(object, "cannot read " + attribute_text(name));
    return value;
}

std::int64_t read_int_attribute(hid_t object, const std::string& name)
{
    const Handle attribute = open_single(object, name, H5T_INTEGER, H5T_INTEGER, "an integer");
    std::int64_t value = 0;
    if (H5Aread(attribute, H5T_NATIVE_INT64, &value) < 0) fail_hdf5(object, "cannot read " + attribute_text(name));
    return value;
}

std::string read_string_attribute(hid_t object, const std::string& name)
{
    std::vector<std::string> values = read_string_array_attribute(object, name);
    if (values.size() != 1)
        throw Failure(path_of(object),
                      attribute_text(name) + " holds " + std::to_string(values.size()) + " strings, expected one");
    return std::move(values.front());
}

std::vector<std::string> read_string_array_attribute(hid_t object, const std::string& name)
{
    const std::string path = path_of(object);
    const std::string what = "cannot read " + attribute_text(name);
    const Handle attribute = open_attribute(object, name);
    const Handle file_type = checked(H5Aget_type(attribute), H5Tclose, path, what);
    if (H5Tget_class(file_type) != H5T_STRING) throw Failure(path, attribute_text(name) + " is not text");
    const Handle space = checked(H5Aget_space(attribute), H5Sclose, path, what);
    const hssize_t count = H5Sget_simple_extent_npoints(space);
    if (count < 0) fail_hdf5(path, what);
    const auto n = static_cast<std::size_t>(count);
    std::vector<std::string> values(n);
    if (n == 0) return values;

    if (H5Tis_variable_str(file_type) > 0) {
        const Handle memory_type = string_type(H5Tget_cset(file_type), path);
        std::vector<char*> texts(n, nullptr);
        if (H5Aread(attribute, memory_type, texts.data()) < 0) fail_hdf5(path, what);
        for (std::size_t i = 0; i < n; ++i)
            if (texts[i]) values[i] = texts[i];
#if H5_VERSION_GE(1, 12, 0)  // 1.10 headers declare H5Treclaim, but only 1.12 ships it
        H5Treclaim(memory_type, space, H5P_DEFAULT, texts.data());
#else
        H5Dvlen_reclaim(memory_type, space, H5P_DEFAULT, texts.data());
#endif
        return values;
    }
    // Fixed-length strings (as other tools may write): NUL-terminated, NUL- or space-padded.
    const std::size_t size = H5Tget_size(file_type);
    std::vector<char> buffer(n * size);
    if (size == 0 || H5Aread(attribute, file_type, buffer.data()) < 0) fail_hdf5(path, what);
    const bool space_padded = H5Tget_strpad(file_type) == H5T_STR_SPACEPAD;
    for (std::size_t i = 0; i < n; ++i) {
        const char* begin = buffer.data() + i * size;
        std::string text(begin, std::find(begin, begin + size, '\0'));
        if (space_padded) text.erase(text.find_last_not_of(' ') + 1);
        values[i] = std::move(text);
    }
    return values;
}

// Datasets ----------------------------------------------------------------------------------------

namespace {

/// Target size of one chunk: large enough for fast compression, small enough for partial reads
/// through HDF5's default 1 MiB chunk cache.
constexpr hsize_t kChunkBytes = 256 * 1024;

hsize_t product(const std::vector<hsize_t>& dims, std::size_t from = 0)
{
    hsize_t n = 1;
    for (std::size_t i = from; i < dims.size(); ++i) n *= dims[i];
    return n;
}

}  // namespace

void write_dataset(hid_t parent, const std::string& name, hid_t file_type, hid_t memory_type, const void* data,
                   const std::vector<hsize_t>& dims, int compression_level)
{
    const std::string object = child_path(parent, name);
    const Handle space = checked(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                                 object, "cannot create dataspace");
    const Handle dcpl = checked(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, object, "cannot create dataset properties");
    const bool empty = product(dims) == 0;
    if (!empty) {
        // Every element is written at once: no fill value needed.
        std::vector<hsize_t> chunk = dims;
        const hsize_t row_bytes = H5Tget_size(file_type) * product(dims, 1);
        chunk[0] = std::clamp<hsize_t>(kChunkBytes / row_bytes, 1, dims[0]);
        if (H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()) < 0 ||
            H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER) < 0)
            fail_hdf5(object, "cannot set chunking");
        if (compression_level > 0 &&
            (H5Pset_shuffle(dcpl) < 0 || H5Pset_deflate(dcpl, static_cast<unsigned>(compression_level)) < 0))
            fail_hdf5(object, "cannot set compression");
        // A checksum per chunk: a damaged chunk is refused on reading instead of read as numbers.
        if (H5Pset_fletcher32(dcpl) < 0) fail_hdf5(object, "cannot set checksums");
    }
    Handle dataset = checked(H5Dcreate2(parent, name.c_str(), file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                             H5Dclose, object, "cannot create dataset");
    if (!empty && H5Dwrite(dataset, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
        fail_hdf5(object, "cannot write dataset");
    // Closing flushes the last chunks through the filters: its failure is a write failure.
    if (!dataset.close()) fail_hdf5(object, "cannot write dataset");
}

namespace {

/// Refuses a dataset whose header claims more values than its stored bytes hold (a damaged shape
/// would otherwise make the reader allocate without bound) or whose chunks are not all there
/// (HDF5 would read the missing ones as whatever the fill setting gives).
void check_storage(hid_t dataset, const std::string& object, std::size_t element_bytes)
{
    const std::vector<hsize_t> dims = dims_of(dataset);
    double claimed = static_cast<double>(element_bytes);
    for (hsize_t d : dims) claimed *= static_cast<double>(d);
    if (claimed == 0.0) return;
    const double stored = static_cast<double>(H5Dget_storage_size(dataset));
    // Deflate expands at most ~1032:1; anything beyond that cannot come from the stored bytes.
    if (claimed > 1100.0 * stored + 4096.0)
        throw Failure(object, "its shape " + shape_text(dims) + " claims " +
                                  std::to_string(static_cast<long long>(claimed)) + " bytes, more than its " +
                                  std::to_string(static_cast<long long>(stored)) +
                                  " stored bytes can hold (corrupt file)");
    const Handle dcpl = checked(H5Dget_create_plist(dataset), H5Pclose, object, "cannot read the dataset's layout");
    if (H5Pget_layout(dcpl) != H5D_CHUNKED) {
        if (stored < claimed)
            throw Failure(object, "holds fewer bytes than its shape claims (truncated or corrupt file)");
        return;
    }
    std::vector<hsize_t> chunk(dims.size());
    if (H5Pget_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()) != static_cast<int>(chunk.size()))
        fail_hdf5(object, "cannot read the dataset's chunks");
    double expected = 1.0;
    for (std::size_t i = 0; i < dims.size(); ++i) {
        if (chunk[i] == 0) throw Failure(object, "has chunks of size 0 (corrupt file)");
        expected *= static_cast<double>((dims[i] + chunk[i] - 1) / chunk[i]);
    }
    hsize_t chunks = 0;
    const Handle space = checked(H5Dget_space(dataset), H5Sclose, object, "cannot read the dataset's shape");
    if (H5Dget_num_chunks(dataset, space, &chunks) < 0) fail_hdf5(object, "cannot count the dataset's chunks");
    if (static_cast<double>(chunks) != expected)
        throw Failure(object, "has " + std::to_string(chunks) + " of its " +
                                  std::to_string(static_cast<long long>(expected)) +
                                  " chunks (truncated or corrupt file)");
}

}  // namespace

Handle open_numeric_dataset(hid_t parent, const std::string& name)
{
    const std::string object = child_path(parent, name);
    if (!has_child(parent, name)) throw Failure(object, "missing dataset");
    Handle dataset = checked(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, object, "cannot open dataset");
    const Handle type = checked(H5Dget_type(dataset), H5Tclose, object, "cannot read the dataset's type");
    const H5T_class_t c = H5Tget_class(type);
    if (c != H5T_INTEGER && c != H5T_FLOAT) throw Failure(object, "does not hold numbers");
    check_storage(dataset, object, H5Tget_size(type));
    return dataset;
}

std::uint32_t attributes_checksum(hid_t object)
{
    const std::string path = path_of(object);
    uLong crc = crc32(0L, Z_NULL, 0);
    const auto add = [&crc](const void* p, std::size_t n) {
        crc = crc32(crc, static_cast<const Bytef*>(p), static_cast<uInt>(n));
    };
    for (const std::string& name : attribute_names(object)) {
        add(name.c_str(), name.size() + 1);
        const Handle attribute = open_attribute(object, name);
        const Handle type = checked(H5Aget_type(attribute), H5Tclose, path, "cannot read " + attribute_text(name));
        const Handle space = checked(H5Aget_space(attribute), H5Sclose, path, "cannot read " + attribute_text(name));
        const hssize_t n = H5Sget_simple_extent_npoints(space);
        if (n < 0 || n > (1 << 24))
            throw Failure(path, attribute_text(name) + " has an unreadable size (corrupt file)");
        const H5T_class_t c = H5Tget_class(type);
        const char tag = c == H5T_STRING ? 's' : c == H5T_INTEGER ? 'i' : c == H5T_FLOAT ? 'f' : '?';
        add(&tag, 1);
        const std::int64_t count = n;
        add(&count, sizeof count);
        if (c == H5T_STRING) {
            for (const std::string& text : read_string_array_attribute(object, name))
                add(text.c_str(), text.size() + 1);
        } else if (c == H5T_INTEGER || c == H5T_FLOAT) {
            const bool integer = c == H5T_INTEGER;
            std::vector<std::int64_t> ints(integer ? static_cast<std::size_t>(n) : 0);
            std::vector<double> reals(integer ? 0 : static_cast<std::size_t>(n));
            if (n > 0 && H5Aread(attribute, integer ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE,
                                 integer ? static_cast<void*>(ints.data()) : static_cast<void*>(reals.data())) < 0)
                fail_hdf5(path, "cannot read " + attribute_text(name));
            add(integer ? static_cast<const void*>(ints.data()) : static_cast<const void*>(reals.data()),
                static_cast<std::size_t>(n) * 8);
        } else {
            throw Failure(path, attribute_text(name) + " is neither text nor numbers");
        }
    }
    return static_cast<std::uint32_t>(crc);
}

std::vector<hsize_t> dims_of(hid_t dataset)
{
    const Handle space = checked(H5Dget_space(dataset), H5Sclose, dataset, "cannot read the dataset's shape");
    const int rank = H5Sget_simple_extent_ndims(space);
    if (rank < 0) fail_hdf5(dataset, "cannot read the dataset's shape");
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
    if (rank > 0 && H5Sget_simple_extent_dims(space, dims.data(), nullptr) < 0)
        fail_hdf5(dataset, "cannot read the dataset's shape");
    return dims;
}

void read_dataset(hid_t dataset, hid_t memory_type, void* out)
{
    if (product(dims_of(dataset)) == 0) return;
    if (H5Dread(dataset, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0)
        fail_hdf5(dataset, "cannot read dataset");
}

std::string shape_text(const std::vector<hsize_t>& dims)
{
    if (dims.empty()) return "a single value";
    std::string text;
    for (hsize_t d : dims) text += (text.empty() ? "" : " x ") + std::to_string(d);
    return text;
}

}  // namespace cratersim::io::detail
