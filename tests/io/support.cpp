// SPDX-License-Identifier: MIT
// Scratch folders, sample runs and raw HDF5 edits for the io tests.
#include "tests/io/support.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

namespace cratersim::test {

namespace fs = std::filesystem;

GrainField sample_grains(std::size_t n, double time_s, std::uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    GrainField g;
    g.resize(n);
    g.time_s = time_s;
    g.material_names = {"sand", "glass \"beads\" \\ fine"};
    for (std::size_t i = 0; i < n; ++i) {
        const auto j = static_cast<Eigen::Index>(i);
        g.position_m.col(j) = Eigen::Vector3d(u(rng), u(rng), u(rng));
        g.velocity_m_s.col(j) = Eigen::Vector3d(u(rng), -0.0, u(rng));
        g.angular_velocity_rad_s.col(j) = Eigen::Vector3d(u(rng) * 1e3, std::numeric_limits<double>::denorm_min(), 0.0);
        g.radius_m(j) = 1.0e-3 + 1.0e-4 * static_cast<double>(i % 3);
        g.material_id[i] = static_cast<std::uint8_t>(i % 2);
    }
    return g;
}

io::RunFile sample_run()
{
    io::RunFile run;
    run.scene = load_default_scene();
    run.scene.output.path = "out/run \"quoted\" \\ name.h5";
    run.created_utc = "2026-03-01T12:00:00Z";
    run.bed = sample_grains(40, 0.0, 1);
    run.grains = sample_grains(50, 0.25, 2);
    run.snapshots = {sample_grains(30, 0.05, 3), sample_grains(0, 0.10, 4), sample_grains(31, 0.15, 5)};

    Trajectory t;
    const Eigen::Index samples = 7;
    t.time_s.resize(static_cast<std::size_t>(samples));
    t.position_m.resize(3, samples);
    t.velocity_m_s.resize(3, samples);
    t.angular_velocity_rad_s.resize(3, samples);
    for (Eigen::Index k = 0; k < samples; ++k) {
        const double s = 0.01 * static_cast<double>(k);
        t.time_s[static_cast<std::size_t>(k)] = s;
        t.position_m.col(k) = Eigen::Vector3d(0.75 * s, -0.02 + 1.3 * s, 1e-5 * s);
        t.velocity_m_s.col(k) = Eigen::Vector3d(0.75, 1.3 - 9.81 * s, 0.0);
        t.angular_velocity_rad_s.col(k) = Eigen::Vector3d(0.0, 0.0, -40.0 + s);
    }
    run.trajectory = t;

    ElevationMap e;
    e.rows = 4;
    e.cols = 5;
    e.cell_size_m = 2.5e-3;
    e.origin_x_m = -6.25e-3;
    e.origin_z_m = -5.0e-3;
    e.reference_level_m = 0.0;
    for (int i = 0; i < e.rows * e.cols; ++i) e.elevation_m.push_back(-1.0e-3f * static_cast<float>(i % 7));
    e.elevation_m[0] = std::numeric_limits<float>::quiet_NaN();
    e.elevation_m[13] = -std::numeric_limits<float>::quiet_NaN();
    run.elevation = e;

    run.crater_metrics = {{"length_x_m", 0.031},
                          {"length_z_m", 0.024},
                          {"aspect_ratio", 0.031 / 0.024},
                          {"rim_height_m", std::numeric_limits<double>::quiet_NaN()},
                          {"area_m2", 5.9e-4}};
    run.crater_class = Classification{"tadpole-like \"tail\" \\ left", 0.125, {{"eccentricity", 0.8}, {"taper", 0.3}}};
    run.fate = Classification{"penetration", 0.5, {{"final_depth_m", 0.012}}};
    run.run_metrics = {{"wall_time_s", 12.5}, {"steps", 125000.0}};
    run.run_notes = {{"end_reason", "projectile at rest: \"speed\" < 1e-3 \\ held"}, {"host", "node-1"}};
    return run;
}

std::string read_bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    std::ostringstream out;
    out << in.rdbuf();
    return out.str();
}

namespace {

/// Raw HDF5 with checks: every failure is a test setup error.
hid_t check(hid_t id, const char* what)
{
    if (id < 0) throw std::runtime_error(std::string("HDF5 test helper failed: ") + what);
    return id;
}

void check(herr_t status, const char* what)
{
    if (status < 0) throw std::runtime_error(std::string("HDF5 test helper failed: ") + what);
}

void replace_root_attribute(const std::string& path, const std::string& name, hid_t type, const void* data)
{
    const hid_t file = check(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "open");
    if (H5Aexists(file, name.c_str()) > 0) check(H5Adelete(file, name.c_str()), "delete attribute");
    const hid_t space = check(H5Screate(H5S_SCALAR), "dataspace");
    const hid_t attribute = check(H5Acreate2(file, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), "create");
    check(H5Awrite(attribute, type, data), "write");
    H5Aclose(attribute);
    H5Sclose(space);
    check(H5Fclose(file), "close");
}

}  // namespace

void create_plain_hdf5(const std::string& path)
{
    check(H5Fclose(check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "create")), "close");
}

void set_root_int_attribute(const std::string& path, const std::string& name, std::int64_t value)
{
    replace_root_attribute(path, name, H5T_NATIVE_INT64, &value);
}

void set_root_string_attribute(const std::string& path, const std::string& name, const std::string& value)
{
    const hid_t type = check(H5Tcopy(H5T_C_S1), "string type");
    check(H5Tset_size(type, H5T_VARIABLE), "string size");
    check(H5Tset_cset(type, H5T_CSET_UTF8), "string cset");
    const char* text = value.c_str();
    replace_root_attribute(path, name, type, &text);
    H5Tclose(type);
}

void delete_object(const std::string& path, const std::string& object)
{
    const hid_t file = check(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "open");
    check(H5Ldelete(file, object.c_str(), H5P_DEFAULT), "delete");
    check(H5Fclose(file), "close");
}

void set_double_attribute(const std::string& path, const std::string& object, const std::string& name, double value)
{
    // Deleted and created again (HDF5 1.10 cannot rewrite an attribute kept in dense storage).
    const hid_t fapl = check(H5Pcreate(H5P_FILE_ACCESS), "file properties");
    check(H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18), "libver");
    const hid_t file = check(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl), "open");
    const hid_t group = check(H5Oopen(file, object.c_str(), H5P_DEFAULT), "open object");
    check(H5Adelete(group, name.c_str()), "delete attribute");
    const hid_t space = check(H5Screate(H5S_SCALAR), "dataspace");
    const hid_t attribute =
        check(H5Acreate2(group, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), "create attribute");
    check(H5Awrite(attribute, H5T_NATIVE_DOUBLE, &value), "write attribute");
    H5Aclose(attribute);
    H5Sclose(space);
    H5Oclose(group);
    H5Pclose(fapl);
    check(H5Fclose(file), "close");
}

void set_dataset_element(const std::string& path, const std::string& dataset, std::uint64_t index, double value)
{
    const hid_t file = check(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "open");
    const hid_t d = check(H5Dopen2(file, dataset.c_str(), H5P_DEFAULT), "open dataset");
    const hid_t space = check(H5Dget_space(d), "dataspace");
    const int rank = H5Sget_simple_extent_ndims(space);
    hsize_t dims[8] = {};
    H5Sget_simple_extent_dims(space, dims, nullptr);
    hsize_t start[8] = {}, count[8] = {};
    hsize_t rest = index;
    for (int i = rank - 1; i >= 0; --i) {
        start[i] = rest % dims[i];
        rest /= dims[i];
        count[i] = 1;
    }
    check(H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr), "select");
    const hsize_t one = 1;
    const hid_t memory = check(H5Screate_simple(1, &one, nullptr), "memory space");
    check(H5Dwrite(d, H5T_NATIVE_DOUBLE, memory, space, H5P_DEFAULT, &value), "write element");
    H5Sclose(memory);
    H5Sclose(space);
    H5Dclose(d);
    check(H5Fclose(file), "close");
}

void replace_with_unwritten_dataset(const std::string& path, const std::string& dataset, std::uint64_t rows)
{
    const hid_t file = check(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "open");
    check(H5Ldelete(file, dataset.c_str(), H5P_DEFAULT), "delete");
    const hsize_t dims = rows, chunk = std::min<hsize_t>(1024, rows);
    const hid_t space = check(H5Screate_simple(1, &dims, nullptr), "dataspace");
    const hid_t dcpl = check(H5Pcreate(H5P_DATASET_CREATE), "properties");
    check(H5Pset_chunk(dcpl, 1, &chunk), "chunk");
    const hid_t d =
        check(H5Dcreate2(file, dataset.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), "create");
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(space);
    check(H5Fclose(file), "close");
}

StringAndHeapStorage text_storage(const std::string& path, const std::string& object, const std::string& name)
{
    const hid_t file = check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open");
    const hid_t attribute =
        check(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), "open attribute");
    const hid_t type = check(H5Aget_type(attribute), "type");
    StringAndHeapStorage s;
    s.variable_length = H5Tis_variable_str(type) > 0;
    H5Tclose(type);
    H5Aclose(attribute);
    const hid_t o = check(H5Oopen(file, object.c_str(), H5P_DEFAULT), "open object");
    H5O_info_t info{};
    check(H5Oget_info2(o, &info, H5O_INFO_META_SIZE), "object info");
    s.attribute_heap_bytes = info.meta_size.attr.heap_size;
    H5Oclose(o);
    check(H5Fclose(file), "close");
    return s;
}

void delete_attribute(const std::string& path, const std::string& object, const std::string& name)
{
    const hid_t file = check(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "open");
    check(H5Adelete_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT), "delete attribute");
    check(H5Fclose(file), "close");
}

double read_double_attribute_raw(const std::string& path, const std::string& object, const std::string& name)
{
    const hid_t file = check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open");
    const hid_t attribute =
        check(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), "open attribute");
    double value = 0.0;
    check(H5Aread(attribute, H5T_NATIVE_DOUBLE, &value), "read attribute");
    H5Aclose(attribute);
    check(H5Fclose(file), "close");
    return value;
}

DatasetStorage dataset_storage(const std::string& path, const std::string& dataset)
{
    const hid_t file = check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open");
    const hid_t d = check(H5Dopen2(file, dataset.c_str(), H5P_DEFAULT), "open dataset");
    const hid_t dcpl = check(H5Dget_create_plist(d), "dataset properties");
    DatasetStorage s;
    s.chunked = H5Pget_layout(dcpl) == H5D_CHUNKED;
    for (int i = 0; i < H5Pget_nfilters(dcpl); ++i) {
        unsigned flags = 0;
        std::size_t n = 0;
        const H5Z_filter_t f = H5Pget_filter2(dcpl, static_cast<unsigned>(i), &flags, &n, nullptr, 0, nullptr, nullptr);
        s.shuffle = s.shuffle || f == H5Z_FILTER_SHUFFLE;
        s.deflate = s.deflate || f == H5Z_FILTER_DEFLATE;
        s.checksum = s.checksum || f == H5Z_FILTER_FLETCHER32;
    }
    H5Pclose(dcpl);
    H5Dclose(d);
    check(H5Fclose(file), "close");
    return s;
}

std::pair<std::uint64_t, std::uint64_t> first_chunk(const std::string& path, const std::string& dataset)
{
    const hid_t file = check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open");
    const hid_t d = check(H5Dopen2(file, dataset.c_str(), H5P_DEFAULT), "open dataset");
    hsize_t offset[2] = {0, 0};
    unsigned filter_mask = 0;
    haddr_t address = 0;
    hsize_t size = 0;
    const hid_t space = check(H5Dget_space(d), "dataspace");
    check(H5Dget_chunk_info(d, space, 0, offset, &filter_mask, &address, &size), "chunk info");
    H5Sclose(space);
    H5Dclose(d);
    check(H5Fclose(file), "close");
    return {address, size};
}

}  // namespace cratersim::test
