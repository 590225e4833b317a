// SPDX-License-Identifier: MIT
#include "io/table.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/errors.h"
#include "io/detail/atomic_file.h"
#include "io/detail/hdf5.h"

namespace cratersim::io {

using detail::checked;
using detail::Failure;
using detail::Handle;

namespace {

bool parse_number(const std::string& s, double& v)
{
    if (s.empty()) {
        v = std::numeric_limits<double>::quiet_NaN();
        return true;
    }
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::string number_text(double v)
{
    if (std::isnan(v)) return {};
    char b[64];
    const auto r = std::to_chars(b, b + sizeof b, v);
    return std::string(b, r.ptr);
}

/// The compound type: per column its offset, size and whether it is a number.
struct Layout {
    std::vector<std::size_t> offset, size;
    std::vector<char> numeric;
    std::size_t row_bytes = 0;
};

Layout layout_of(const TextTable& t)
{
    Layout l;
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
        const bool num = numeric_column(t, c);
        std::size_t size = sizeof(double);
        if (!num) {
            size = 1;
            for (const auto& r : t.rows) size = std::max(size, r[c].size());
        }
        l.offset.push_back(l.row_bytes);
        l.size.push_back(size);
        l.numeric.push_back(num ? 1 : 0);
        l.row_bytes += size;
    }
    return l;
}

void write_file(const std::string& file_name, const std::string& name, const TextTable& t, const std::string& title)
{
    const Layout l = layout_of(t);
    const Handle type = checked(H5Tcreate(H5T_COMPOUND, std::max<std::size_t>(l.row_bytes, 1)), H5Tclose, "",
                                "cannot create the table's type");
    std::vector<Handle> strings;
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
        hid_t field = H5T_NATIVE_DOUBLE;
        if (!l.numeric[c]) {
            strings.push_back(checked(H5Tcopy(H5T_C_S1), H5Tclose, "", "cannot create a string type"));
            if (H5Tset_size(strings.back(), l.size[c]) < 0 || H5Tset_strpad(strings.back(), H5T_STR_NULLPAD) < 0 ||
                H5Tset_cset(strings.back(), H5T_CSET_UTF8) < 0)
                detail::fail_hdf5("", "cannot size a string type");
            field = strings.back();
        }
        if (H5Tinsert(type, t.columns[c].c_str(), l.offset[c], field) < 0)
            detail::fail_hdf5("", "cannot add the field " + t.columns[c]);
    }
    std::vector<char> buffer(t.rows.size() * l.row_bytes, '\0');
    for (std::size_t r = 0; r < t.rows.size(); ++r) {
        char* row = buffer.data() + r * l.row_bytes;
        for (std::size_t c = 0; c < t.columns.size(); ++c) {
            const std::string& f = t.rows[r][c];
            if (l.numeric[c]) {
                double v = 0.0;
                parse_number(f, v);
                std::memcpy(row + l.offset[c], &v, sizeof v);
            } else {
                std::memcpy(row + l.offset[c], f.data(), f.size());
            }
        }
    }
    const Handle fapl = checked(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "", "cannot create file properties");
    if (H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18) < 0) detail::fail_hdf5("", "cannot set properties");
    Handle file = checked(H5Fcreate(file_name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), H5Fclose, "",
                          "cannot create " + file_name);
    const hsize_t dims[1] = {t.rows.size()};
    const Handle space = checked(H5Screate_simple(1, dims, nullptr), H5Sclose, "", "cannot create a dataspace");
    {
        const Handle ds = checked(H5Dcreate2(file, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                                  H5Dclose, "/" + name, "cannot create the table");
        if (!buffer.empty() && H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()) < 0)
            detail::fail_hdf5("/" + name, "cannot write the table");
        detail::write_attribute(ds, "CLASS", std::string("TABLE"));
        detail::write_attribute(ds, "VERSION", std::string("3.0"));
        detail::write_attribute(ds, "TITLE", title);
        for (std::size_t c = 0; c < t.columns.size(); ++c)
            detail::write_attribute(ds, "FIELD_" + std::to_string(c) + "_NAME", t.columns[c]);
    }
    if (!file.close()) detail::fail_hdf5("", "cannot finish " + file_name);
}

}  // namespace

bool numeric_column(const TextTable& t, std::size_t c)
{
    for (const auto& r : t.rows) {
        double v = 0.0;
        if (!parse_number(r[c], v)) return false;
    }
    return true;
}

void write_table_h5(const std::string& path, const std::string& name, const TextTable& t, const std::string& title)
{
    for (std::size_t r = 0; r < t.rows.size(); ++r)
        if (t.rows[r].size() != t.columns.size())
            throw InputError(path + ": row " + std::to_string(r + 1) + " has " + std::to_string(t.rows[r].size()) +
                             " fields for " + std::to_string(t.columns.size()) + " columns");
    const detail::QuietErrors quiet;
    try {
        detail::AtomicFile h5(path);
        write_file(h5.temp_path(), name, t, title);
        h5.commit();
    } catch (const Failure& f) {
        throw IoError(path + ": " + (f.object().empty() ? "" : f.object() + ": ") + f.what());
    } catch (const IoError& e) {
        throw IoError(path + ": " + e.what());
    }
}

TextTable read_table_h5(const std::string& path, const std::string& name)
{
    const detail::QuietErrors quiet;
    try {
        const Handle file =
            checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "", "cannot open as HDF5");
        const Handle ds =
            checked(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose, "/" + name, "cannot open the table");
        if (detail::read_string_attribute(ds, "CLASS") != "TABLE") throw Failure("/" + name, "not an HDF5 table");
        const Handle type = checked(H5Dget_type(ds), H5Tclose, "/" + name, "cannot read the table's type");
        if (H5Tget_class(type) != H5T_COMPOUND) throw Failure("/" + name, "not a compound dataset");
        const int n = H5Tget_nmembers(type);
        TextTable t;
        std::vector<char> numeric;
        std::vector<std::size_t> offset, size;
        for (int c = 0; c < n; ++c) {
            char* field = H5Tget_member_name(type, static_cast<unsigned>(c));
            t.columns.emplace_back(field ? field : "");
            H5free_memory(field);
            numeric.push_back(H5Tget_member_class(type, static_cast<unsigned>(c)) == H5T_FLOAT ? 1 : 0);
            offset.push_back(H5Tget_member_offset(type, static_cast<unsigned>(c)));
            const Handle member = checked(H5Tget_member_type(type, static_cast<unsigned>(c)), H5Tclose, "/" + name,
                                          "cannot read a field's type");
            size.push_back(H5Tget_size(member));
            if (numeric.back() && size.back() != sizeof(double))
                throw Failure("/" + name, "field " + t.columns.back() + " is not float64");
        }
        const std::size_t row_bytes = H5Tget_size(type);
        const auto dims = detail::dims_of(ds);
        if (dims.size() != 1) throw Failure("/" + name, "not one-dimensional");
        std::vector<char> buffer(dims[0] * row_bytes);
        if (!buffer.empty() && H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()) < 0)
            detail::fail_hdf5("/" + name, "cannot read the table");
        for (hsize_t r = 0; r < dims[0]; ++r) {
            const char* row = buffer.data() + r * row_bytes;
            std::vector<std::string> fields;
            for (int c = 0; c < n; ++c) {
                if (numeric[c]) {
                    double v = 0.0;
                    std::memcpy(&v, row + offset[c], sizeof v);
                    fields.push_back(number_text(v));
                } else {
                    const char* s = row + offset[c];
                    fields.emplace_back(s, strnlen(s, size[c]));
                }
            }
            t.rows.push_back(std::move(fields));
        }
        return t;
    } catch (const Failure& f) {
        throw InputError(path + ": " + (f.object().empty() ? "" : f.object() + ": ") + f.what());
    }
}

}  // namespace cratersim::io
