// SPDX-License-Identifier: MIT
// Writing and reading the HDF5 run file (schema in run_file.h): the writer, then the reader, each
// taking the parts of a RunFile in schema order.
#include "io/run_file.h"

#include <array>
#include <climits>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <type_traits>
#include <variant>

#include <zlib.h>

#include "core/errors.h"
#include "core/input_file.h"
#include "io/detail/atomic_file.h"
#include "io/detail/hdf5.h"
#include "io/detail/layout.h"
#include "io/detail/xdmf.h"

namespace cratersim::io {

namespace fs = std::filesystem;
using namespace detail;

namespace {

// Shared by writer and reader ---------------------------------------------------------------------

/// The N x 3 datasets of a grain field and a trajectory, in file order.
template <class Field>
using Vectors = std::array<std::pair<const char*, Eigen::Matrix3Xd Field::*>, 3>;
constexpr Vectors<GrainField> kGrainVectors{{{kPositionDataset, &GrainField::position_m},
                                             {kVelocityDataset, &GrainField::velocity_m_s},
                                             {kAngularVelocityDataset, &GrainField::angular_velocity_rad_s}}};
constexpr Vectors<Trajectory> kTrajectoryVectors{{{kPositionDataset, &Trajectory::position_m},
                                                  {kVelocityDataset, &Trajectory::velocity_m_s},
                                                  {kAngularVelocityDataset, &Trajectory::angular_velocity_rad_s}}};

/// Throws unless every vector of `field` has `n` columns (one per grain or sample).
template <class Field>
void check_columns(const Field& field, const Vectors<Field>& vectors, Eigen::Index n, const std::string& object,
                   const char* per)
{
    for (const auto& [key, member] : vectors)
        if ((field.*member).cols() != n)
            throw Failure(object, std::string(key) + " has " + std::to_string((field.*member).cols()) +
                                      " columns for " + std::to_string(n) + " " + per);
}

void check_material_ids(const GrainField& g, const std::string& object)
{
    for (std::size_t i = 0; i < g.material_id.size(); ++i)
        if (g.material_id[i] >= g.material_names.size())
            throw Failure(object, "grain " + std::to_string(i) + " has material_id " +
                                      std::to_string(g.material_id[i]) + " but there are " +
                                      std::to_string(g.material_names.size()) + " material names");
}

// Checksums of what HDF5 leaves unchecked: text and attribute values (root attributes, int64).
constexpr const char* kSceneTomlCrc = "scene_toml_crc32";
constexpr const char* kSceneAttributesCrc = "scene_attributes_crc32";

std::uint32_t text_crc32(const std::string& text)
{
    return static_cast<std::uint32_t>(
        crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(text.data()), static_cast<uInt>(text.size())));
}

// Values a reader accepts: what a run can produce, with room; beyond is a damaged file.
constexpr double kMaxAbsPosition = 1e6;  // m
constexpr double kMaxRadius = 10.0;  // m

/// Text from a file, fit for a one-line message: control characters escaped, at most 60 bytes.
std::string quoted_text(const std::string& text)
{
    std::string out;
    for (char c : text.substr(0, 60)) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '\n') out += "\\n";
        else if (u < 0x20 || u == 0x7f) {
            char b[8];
            std::snprintf(b, sizeof b, "\\x%02x", u);
            out += b;
        } else out += c;
    }
    return text.size() > 60 ? out + "..." : out;
}

std::string number_text(double v)
{
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

std::string vector_text(const Eigen::Vector3d& v)
{
    char b[96];
    std::snprintf(b, sizeof b, "(%g, %g, %g)", v.x(), v.y(), v.z());
    return b;
}

/// Throws unless every column of `m` is finite (and within +-bound when bound > 0).
void check_vectors(const Eigen::Matrix3Xd& m, const std::string& object, const char* key, const char* per, double bound)
{
    for (Eigen::Index i = 0; i < m.cols(); ++i) {
        const Eigen::Vector3d v = m.col(i);
        if (!v.allFinite() || (bound > 0 && v.cwiseAbs().maxCoeff() > bound))
            throw Failure(object,
                          std::string(per) + " " + std::to_string(i) + " has " + key + " = " + vector_text(v) +
                              (v.allFinite() ? ": beyond +-1e6 m (corrupt file)" : ": not finite (corrupt file)"));
    }
}

constexpr const char* kBedContactsGroup = "bed_contacts";

/// Throws unless the contact field is consistent: a width of 0-6 (0 only without contacts), as
/// many values as contacts x width, every grain index below `grains` (the bed's size), the two
/// grains of a pair different, finite history.
void check_contacts(const ContactField& c, std::size_t grains, const std::string& object)
{
    if (c.width < 0 || c.width > 6 || (c.width == 0 && !c.empty()))
        throw Failure(object, "width " + std::to_string(c.width) + ": allowed 1-6 values per contact (corrupt file)");
    const auto w = static_cast<std::size_t>(c.width);
    if (c.pair_grains.size() % 2 != 0 || c.pair_history.size() != c.pair_count() * w ||
        c.wall_index.size() != c.wall_count() || c.wall_history.size() != c.wall_count() * w)
        throw Failure(object, "the contact datasets do not agree in length (corrupt file)");
    for (std::size_t k = 0; k < c.pair_count(); ++k)
        if (c.pair_grains[2 * k] >= grains || c.pair_grains[2 * k + 1] >= grains ||
            c.pair_grains[2 * k] == c.pair_grains[2 * k + 1])
            throw Failure(object, "contact " + std::to_string(k) + " joins grains " +
                                      std::to_string(c.pair_grains[2 * k]) + " and " +
                                      std::to_string(c.pair_grains[2 * k + 1]) + " of a bed of " +
                                      std::to_string(grains) + " (corrupt file)");
    for (const GrainIndex g : c.wall_grains)
        if (g >= grains)
            throw Failure(object, "a wall contact names grain " + std::to_string(g) + " of a bed of " +
                                      std::to_string(grains) + " (corrupt file)");
    for (const float h : c.pair_history)
        if (!std::isfinite(h)) throw Failure(object, "pair_history holds a value that is not finite (corrupt file)");
    for (const double h : c.wall_history)
        if (!std::isfinite(h)) throw Failure(object, "wall_history holds a value that is not finite (corrupt file)");
}

void check_grain_values(const GrainField& g, const std::string& object)
{
    if (!std::isfinite(g.time_s)) throw Failure(object, "time_s is not a finite number (corrupt file)");
    for (Eigen::Index i = 0; i < g.radius_m.size(); ++i)
        if (!(g.radius_m[i] > 0.0 && g.radius_m[i] <= kMaxRadius))
            throw Failure(object, "grain " + std::to_string(i) + " has radius_m = " + number_text(g.radius_m[i]) +
                                      ": allowed (0, 10] m (corrupt file)");
    check_vectors(g.position_m, object, kPositionDataset, "grain", kMaxAbsPosition);
    check_vectors(g.velocity_m_s, object, kVelocityDataset, "grain", 0.0);
    check_vectors(g.angular_velocity_rad_s, object, kAngularVelocityDataset, "grain", 0.0);
}

void check_trajectory_values(const Trajectory& t, const std::string& object)
{
    for (std::size_t k = 0; k < t.time_s.size(); ++k)
        if (!std::isfinite(t.time_s[k]) || (k > 0 && t.time_s[k] < t.time_s[k - 1]))
            throw Failure(object, "sample " + std::to_string(k) + " has time_s = " + number_text(t.time_s[k]) +
                                      ": times must be finite and increasing (corrupt file)");
    check_vectors(t.position_m, object, kPositionDataset, "sample", kMaxAbsPosition);
    check_vectors(t.velocity_m_s, object, kVelocityDataset, "sample", 0.0);
    check_vectors(t.angular_velocity_rad_s, object, kAngularVelocityDataset, "sample", 0.0);
}

void check_elevation_values(const ElevationMap& e, const std::string& object)
{
    if (e.elevation_m.empty()) return;  // 0 x 0: no geometry to check
    if (!(std::isfinite(e.cell_size_m) && e.cell_size_m > 0.0))
        throw Failure(object,
                      "cell_size_m = " + number_text(e.cell_size_m) + ": must be positive and finite (corrupt file)");
    if (!std::isfinite(e.origin_x_m) || !std::isfinite(e.origin_z_m) || !std::isfinite(e.reference_level_m))
        throw Failure(object, "origin or reference level is not finite (corrupt file)");
    for (std::size_t i = 0; i < e.elevation_m.size(); ++i)
        if (std::isinf(e.elevation_m[i]))
            throw Failure(object,
                          "cell " + std::to_string(i) + " holds an infinite elevation (no-data is NaN; corrupt file)");
}

std::string utc_now()
{
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    char text[32];
    std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
    return text;
}

// Writer ------------------------------------------------------------------------------------------

class Writer {
public:
    explicit Writer(const WriteOptions& options) : options_(options) {}

    void write(hid_t file, const RunFile& run)
    {
        const Handle root = checked(H5Gopen2(file, "/", H5P_DEFAULT), H5Gclose, "/", "cannot open the root group");
        write_attribute(root, "schema", std::string(kRunSchemaName));
        write_attribute(root, "schema_version", std::int64_t{kRunSchemaVersion});
        write_attribute(root, "program_version", run.program_version);
        write_attribute(root, "git_hash", run.git_hash);
        write_attribute(root, "created_utc", run.created_utc.empty() ? utc_now() : run.created_utc);
        const std::string scene_toml = to_toml(run.scene);
        write_attribute(root, "scene_toml", scene_toml);
        write_attribute(root, kSceneTomlCrc, std::int64_t{text_crc32(scene_toml)});
        done("/");

        {
            const Handle scene = create_group(root, "scene");
            write_flattened(scene, scene_report(run.scene), "");
            // The values as read back: attributes have no checksum of their own.
            write_attribute(root, kSceneAttributesCrc, std::int64_t{attributes_checksum(scene)});
        }
        done("/scene");

        if (run.bed) write_grain_field(root, "bed", *run.bed);
        if (run.bed_contacts) write_contacts(root, *run.bed_contacts, run.bed ? run.bed->size() : 0);
        if (run.grains) write_grain_field(root, "grains", *run.grains);
        if (!run.snapshots.empty()) {
            const Handle snapshots = create_group(root, "snapshots");
            for (std::size_t i = 0; i < run.snapshots.size(); ++i)
                write_grain_field(snapshots, snapshot_name(i), run.snapshots[i]);
        }
        if (run.trajectory) write_trajectory(root, *run.trajectory);
        if (run.elevation) write_elevation(root, *run.elevation);
        {
            const Handle crater = create_group(root, "crater");
            write_metrics(crater, run.crater_metrics);
            if (run.crater_class) write_classification(crater, "class", *run.crater_class);
        }
        done("/crater");
        if (run.fate) {
            write_classification(root, "fate", *run.fate);
            done("/fate");
        }
        {
            const Handle group = create_group(root, "run");
            write_metrics(group, run.run_metrics);
            for (const auto& [key, text] : run.run_notes) write_attribute(group, key, text);
            for (const auto& [name, values] : run.run_series)
                write_dataset(group, name, values.data(), {static_cast<hsize_t>(values.size())},
                              options_.compression_level);
        }
        done("/run");
    }

private:
    void done(const std::string& object)
    {
        if (options_.progress) options_.progress(object);
    }

    template <class T>
    void dataset(hid_t group, const std::string& name, const T* data, const std::vector<hsize_t>& dims)
    {
        write_dataset(group, name, data, dims, options_.compression_level);
        done(child_path(group, name));
    }

    /// The N x 3 datasets of `field`. Eigen's column-major 3 x N storage is exactly a row-major
    /// N x 3 array.
    template <class Field>
    void write_vectors(hid_t group, const Field& field, const Vectors<Field>& vectors, hsize_t rows)
    {
        for (const auto& [key, member] : vectors) dataset(group, key, (field.*member).data(), {rows, 3});
    }

    /// Scene report entries as attributes with dotted names (`impact.alpha_deg`).
    void write_flattened(hid_t group, const Report& report, const std::string& prefix)
    {
        for (const auto& [key, value] : report.entries()) {
            const std::string name = prefix + key;
            std::visit(
                [&](const auto& v) {
                    using T = std::decay_t<decltype(v)>;
                    if constexpr (std::is_same_v<T, std::unique_ptr<Report>>) write_flattened(group, *v, name + ".");
                    // Flags as 0/1 integers: HDF5 has no boolean type of its own.
                    else if constexpr (std::is_same_v<T, bool>) write_attribute(group, name, std::int64_t{v ? 1 : 0});
                    else write_attribute(group, name, v);
                },
                value);
        }
    }

    void write_grain_field(hid_t parent, const std::string& name, const GrainField& g)
    {
        const std::string object = child_path(parent, name);
        const auto n = static_cast<Eigen::Index>(g.size());
        check_columns(g, kGrainVectors, n, object, "grains");
        if (g.material_id.size() != g.size())
            throw Failure(object, "material_id has " + std::to_string(g.material_id.size()) + " entries for " +
                                      std::to_string(n) + " grains");
        check_material_ids(g, object);

        const Handle group = create_group(parent, name);
        write_attribute(group, "time_s", g.time_s);
        write_attribute(group, "material_names", g.material_names);
        const auto rows = static_cast<hsize_t>(n);
        write_vectors(group, g, kGrainVectors, rows);
        dataset(group, kRadiusDataset, g.radius_m.data(), {rows});
        dataset(group, kMaterialIdDataset, g.material_id.data(), {rows});
    }

    void write_contacts(hid_t parent, const ContactField& c, std::size_t grains)
    {
        const std::string object = child_path(parent, kBedContactsGroup);
        check_contacts(c, grains, object);
        const Handle group = create_group(parent, kBedContactsGroup);
        write_attribute(group, "width", std::int64_t{c.width});
        const auto pairs = static_cast<hsize_t>(c.pair_count()), walls = static_cast<hsize_t>(c.wall_count());
        const auto w = static_cast<hsize_t>(c.width);
        dataset(group, "pair_grains", c.pair_grains.data(), {pairs, 2});
        dataset(group, "pair_history", c.pair_history.data(), {pairs, w});
        dataset(group, "wall_grains", c.wall_grains.data(), {walls});
        dataset(group, "wall_index", c.wall_index.data(), {walls});
        dataset(group, "wall_history", c.wall_history.data(), {walls, w});
        done("/" + std::string(kBedContactsGroup));
    }

    void write_trajectory(hid_t parent, const Trajectory& t)
    {
        const auto n = static_cast<Eigen::Index>(t.size());
        check_columns(t, kTrajectoryVectors, n, child_path(parent, "trajectory"), "samples");
        const Handle group = create_group(parent, "trajectory");
        const auto rows = static_cast<hsize_t>(n);
        dataset(group, "time_s", t.time_s.data(), {rows});
        write_vectors(group, t, kTrajectoryVectors, rows);
    }

    void write_elevation(hid_t parent, const ElevationMap& e)
    {
        const std::string object = child_path(parent, "elevation");
        if (e.rows < 0 || e.cols < 0 || e.elevation_m.size() != static_cast<std::size_t>(e.rows) * e.cols)
            throw Failure(object, "elevation_m has " + std::to_string(e.elevation_m.size()) + " cells for " +
                                      std::to_string(e.rows) + " x " + std::to_string(e.cols));
        const Handle group = create_group(parent, "elevation");
        write_attribute(group, "cell_size_m", e.cell_size_m);
        write_attribute(group, "origin_x_m", e.origin_x_m);
        write_attribute(group, "origin_z_m", e.origin_z_m);
        write_attribute(group, "reference_level_m", e.reference_level_m);
        dataset(group, "elevation_m", e.elevation_m.data(),
                {static_cast<hsize_t>(e.rows), static_cast<hsize_t>(e.cols)});
    }

    static void write_metrics(hid_t group, const Metrics& metrics)
    {
        for (const auto& [key, value] : metrics) write_attribute(group, key, value);
    }

    static void write_classification(hid_t parent, const std::string& name, const Classification& c)
    {
        const Handle group = create_group(parent, name);
        write_attribute(group, "label", c.label);
        write_attribute(group, "margin", c.margin);
        const Handle features = create_group(group, "features");
        write_metrics(features, c.features);
    }

    const WriteOptions& options_;
};

void write_hdf5(const std::string& file_name, const RunFile& run, const WriteOptions& options)
{
    const Handle fapl = checked(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "", "cannot create file properties");
    // HDF5 1.8 format: attribute creation order and large attributes, readable by HDF5 >= 1.8.
    // SEMI: closing the file fails, rather than waits, if an object were still open.
    if (H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18) < 0 ||
        H5Pset_fclose_degree(fapl, H5F_CLOSE_SEMI) < 0)
        fail_hdf5("", "cannot set file properties");
    const Handle fcpl = checked(H5Pcreate(H5P_FILE_CREATE), H5Pclose, "", "cannot create file properties");
    keep_in_header(fcpl, "/");
    Handle file =
        checked(H5Fcreate(file_name.c_str(), H5F_ACC_TRUNC, fcpl, fapl), H5Fclose, "", "cannot create " + file_name);
    Writer(options).write(file, run);
    if (!file.close()) fail_hdf5("", "cannot finish " + file_name);
}

// Reader ------------------------------------------------------------------------------------------

/// Opens a numeric dataset and checks that its shape is `expected`.
Handle open_shaped(hid_t group, const std::string& name, const std::vector<hsize_t>& expected, const char* per)
{
    Handle dataset = open_numeric_dataset(group, name);
    const auto dims = dims_of(dataset);
    if (dims != expected)
        throw Failure(child_path(group, name), "has shape " + shape_text(dims) + ", expected " + shape_text(expected) +
                                                   " (one row per " + per + ")");
    return dataset;
}

/// Reads the N x 3 datasets of `field` (see write_vectors).
template <class Field>
void read_vectors(hid_t group, Field& field, const Vectors<Field>& vectors, hsize_t rows, const char* per)
{
    for (const auto& [key, member] : vectors) {
        (field.*member).resize(3, static_cast<Eigen::Index>(rows));
        read_dataset(open_shaped(group, key, {rows, 3}, per), (field.*member).data());
    }
}

/// Opens a one-dimensional numeric dataset and returns its length.
hsize_t length_of(hid_t dataset)
{
    const auto dims = dims_of(dataset);
    if (dims.size() != 1) throw Failure(path_of(dataset), "has shape " + shape_text(dims) + ", expected a list");
    return dims[0];
}

Metrics read_metrics(hid_t group)
{
    Metrics metrics;
    for (const auto& name : attribute_names(group)) metrics.emplace_back(name, read_double_attribute(group, name));
    return metrics;
}

GrainField read_grain_field(hid_t parent, const std::string& name)
{
    const Handle group = open_group(parent, name);
    GrainField g;
    g.time_s = read_double_attribute(group, "time_s");
    g.material_names = read_string_array_attribute(group, "material_names");
    const Handle radius = open_numeric_dataset(group, kRadiusDataset);
    const hsize_t n = length_of(radius);
    g.resize(static_cast<std::size_t>(n));
    read_dataset(radius, g.radius_m.data());
    read_vectors(group, g, kGrainVectors, n, "grain");
    read_dataset(open_shaped(group, kMaterialIdDataset, {n}, "grain"), g.material_id.data());
    check_material_ids(g, path_of(group));
    check_grain_values(g, path_of(group));
    return g;
}

ContactField read_contacts(hid_t parent, std::size_t grains)
{
    const Handle group = open_group(parent, kBedContactsGroup);
    ContactField c;
    const std::int64_t width = read_int_attribute(group, "width");
    if (width < 0 || width > 6)
        throw Failure(path_of(group),
                      "width " + std::to_string(width) + ": allowed 1-6 values per contact (corrupt file)");
    c.width = static_cast<int>(width);
    const auto w = static_cast<hsize_t>(width);
    const Handle pairs = open_numeric_dataset(group, "pair_grains");
    const auto dims = dims_of(pairs);
    if (dims.size() != 2 || dims[1] != 2)
        throw Failure(path_of(pairs), "has shape " + shape_text(dims) + ", expected contacts x 2");
    const hsize_t p = dims[0];
    c.pair_grains.resize(static_cast<std::size_t>(2 * p));
    read_dataset(pairs, c.pair_grains.data());
    c.pair_history.resize(static_cast<std::size_t>(p * w));
    read_dataset(open_shaped(group, "pair_history", {p, w}, "contact"), c.pair_history.data());
    const Handle walls = open_numeric_dataset(group, "wall_grains");
    const hsize_t n = length_of(walls);
    c.wall_grains.resize(static_cast<std::size_t>(n));
    read_dataset(walls, c.wall_grains.data());
    c.wall_index.resize(static_cast<std::size_t>(n));
    read_dataset(open_shaped(group, "wall_index", {n}, "contact"), c.wall_index.data());
    c.wall_history.resize(static_cast<std::size_t>(n * w));
    read_dataset(open_shaped(group, "wall_history", {n, w}, "contact"), c.wall_history.data());
    check_contacts(c, grains, path_of(group));
    return c;
}

Trajectory read_trajectory(hid_t parent)
{
    const Handle group = open_group(parent, "trajectory");
    Trajectory t;
    const Handle time = open_numeric_dataset(group, "time_s");
    const hsize_t n = length_of(time);
    t.time_s.resize(static_cast<std::size_t>(n));
    read_dataset(time, t.time_s.data());
    read_vectors(group, t, kTrajectoryVectors, n, "sample");
    check_trajectory_values(t, path_of(group));
    return t;
}

ElevationMap read_elevation(hid_t parent)
{
    const Handle group = open_group(parent, "elevation");
    ElevationMap e;
    e.cell_size_m = read_double_attribute(group, "cell_size_m");
    e.origin_x_m = read_double_attribute(group, "origin_x_m");
    e.origin_z_m = read_double_attribute(group, "origin_z_m");
    e.reference_level_m = read_double_attribute(group, "reference_level_m");
    const Handle data = open_numeric_dataset(group, "elevation_m");
    const auto dims = dims_of(data);
    if (dims.size() != 2 || dims[0] > INT_MAX || dims[1] > INT_MAX)
        throw Failure(path_of(data), "has shape " + shape_text(dims) + ", expected rows x cols");
    e.rows = static_cast<int>(dims[0]);
    e.cols = static_cast<int>(dims[1]);
    e.elevation_m.resize(static_cast<std::size_t>(dims[0] * dims[1]));
    read_dataset(data, e.elevation_m.data());
    check_elevation_values(e, path_of(group));
    return e;
}

Classification read_classification(hid_t parent, const std::string& name)
{
    const Handle group = open_group(parent, name);
    Classification c;
    c.label = read_string_attribute(group, "label");
    c.margin = read_double_attribute(group, "margin");
    c.features = read_metrics(open_group(group, "features"));
    return c;
}

/// Refuses files of another schema, or of a newer version, before anything else is read.
int read_schema_version(hid_t root)
{
    if (!has_attribute(root, "schema")) throw Failure("", "not a cratersim run file (no `schema` attribute)");
    const std::string schema = read_string_attribute(root, "schema");
    if (schema != kRunSchemaName)
        throw Failure("", "not a cratersim run file: its schema is \"" + quoted_text(schema) + "\", expected \"" +
                              kRunSchemaName + "\"");
    const std::int64_t version = read_int_attribute(root, "schema_version");
    if (version > kRunSchemaVersion)
        throw Failure("", "schema version " + std::to_string(version) + " is newer than this cratersim reads (" +
                              std::to_string(kRunSchemaVersion) + "): read it with a newer cratersim");
    if (version < 1) throw Failure("", "invalid schema version " + std::to_string(version));
    return static_cast<int>(version);
}

RunFile read_hdf5(const std::string& path)
{
    const Handle fapl = checked(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "", "cannot create file properties");
    if (H5Pset_fclose_degree(fapl, H5F_CLOSE_SEMI) < 0) fail_hdf5("", "cannot set file properties");
    const Handle file = checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl), H5Fclose, "", "corrupt HDF5 file");
    const Handle root = checked(H5Gopen2(file, "/", H5P_DEFAULT), H5Gclose, "", "corrupt HDF5 file");

    RunFile run;
    run.schema_version = read_schema_version(root);
    run.program_version = read_string_attribute(root, "program_version");
    run.git_hash = read_string_attribute(root, "git_hash");
    run.created_utc = read_string_attribute(root, "created_utc");
    const std::string scene_toml = read_string_attribute(root, "scene_toml");
    // Files written before the checksums existed have none; then only the revalidation checks.
    if (has_attribute(root, kSceneTomlCrc) &&
        read_int_attribute(root, kSceneTomlCrc) != std::int64_t{text_crc32(scene_toml)})
        throw Failure("", "scene_toml does not match its checksum (corrupt file)");
    if (has_attribute(root, kSceneAttributesCrc)) {
        const Handle scene = open_group(root, "scene");
        if (read_int_attribute(root, kSceneAttributesCrc) != std::int64_t{attributes_checksum(scene)})
            throw Failure("/scene", "its attributes do not match their checksum (corrupt file)");
    }
    run.scene = load_scene_text(scene_toml, path + ":/scene_toml");

    if (has_child(root, "bed")) run.bed = read_grain_field(root, "bed");
    if (has_child(root, kBedContactsGroup)) run.bed_contacts = read_contacts(root, run.bed ? run.bed->size() : 0);
    if (has_child(root, "grains")) run.grains = read_grain_field(root, "grains");
    if (has_child(root, "snapshots")) {
        const Handle snapshots = open_group(root, "snapshots");
        const std::size_t count = child_count(snapshots);
        for (std::size_t i = 0; i < count; ++i) run.snapshots.push_back(read_grain_field(snapshots, snapshot_name(i)));
    }
    if (has_child(root, "trajectory")) run.trajectory = read_trajectory(root);
    if (has_child(root, "elevation")) run.elevation = read_elevation(root);
    {
        const Handle crater = open_group(root, "crater");
        run.crater_metrics = read_metrics(crater);
        if (has_child(crater, "class")) run.crater_class = read_classification(crater, "class");
    }
    if (has_child(root, "fate")) run.fate = read_classification(root, "fate");
    const Handle group = open_group(root, "run");
    for (const auto& name : attribute_names(group)) {
        if (attribute_is_string(group, name)) run.run_notes.emplace_back(name, read_string_attribute(group, name));
        else run.run_metrics.emplace_back(name, read_double_attribute(group, name));
    }
    for (const auto& name : child_names(group)) {
        const Handle data = open_numeric_dataset(group, name);
        const auto dims = dims_of(data);
        if (dims.size() != 1) throw Failure(path_of(data), "has shape " + shape_text(dims) + ", expected a 1-D series");
        std::vector<double> values(static_cast<std::size_t>(dims[0]));
        read_dataset(data, values.data());
        run.run_series.emplace_back(name, std::move(values));
    }
    return run;
}

/// `path: reason` or `path: /object: reason` (the root group is the file itself).
Diagnostic diagnostic(const std::string& path, const Failure& f)
{
    return Diagnostic{path, 0, f.object() == "/" ? "" : f.object(), f.what()};
}

/// A one-line reason why `path` is not an HDF5 file at all, or empty if it is one.
std::string not_hdf5_reason(const std::string& path)
{
    if (std::string reason = unreadable_reason(path); !reason.empty())
        return reason == "is a folder, not a file" ? "is a folder, not a run file" : reason;
    std::error_code ec;
    if (fs::file_size(path, ec) == 0 && !ec) return "empty file (0 bytes), not a run file";
    const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
    if (is_hdf5 < 0) {
        const std::string hdf5 = take_hdf5_error();
        return "cannot be read" + (hdf5.empty() ? std::string() : ": " + hdf5);
    }
    if (is_hdf5 == 0) return "not an HDF5 file (no HDF5 signature; is it a run file?)";
    return "";
}

}  // namespace

std::string run_note(const RunFile& run, const std::string& key, const std::string& otherwise)
{
    for (const auto& [k, v] : run.run_notes)
        if (k == key) return v;
    return otherwise;
}

std::string xdmf_path(const std::string& run_path) { return fs::path(run_path).replace_extension(".xmf").string(); }

bool is_hdf5_file(const std::string& path)
{
    const QuietErrors quiet;
    const bool yes = not_hdf5_reason(path).empty();
    take_hdf5_error();  // nothing left on the error stack for the next call to report
    return yes;
}

void write_run_file(const std::string& path, const RunFile& run, const WriteOptions& options)
{
    if (options.compression_level < 0 || options.compression_level > 9)
        throw IoError(path + ": compression level " + std::to_string(options.compression_level) + " is outside 0 to 9");
    const QuietErrors quiet;
    try {
        // Through a symbolic link, the file it names is replaced and the sidecar goes beside it.
        AtomicFile h5(path);
        write_hdf5(h5.temp_path(), run, options);
        AtomicFile xmf(xdmf_path(h5.final_path()));
        write_text_file(xmf.temp_path(), xdmf_document(run, fs::path(h5.final_path()).filename().string()));
        // The run file first: a crash between the two renames leaves a complete run file with
        // a stale or missing sidecar, never a sidecar that describes a file not there.
        h5.commit();
        xmf.commit();
    } catch (const Failure& f) {
        throw IoError(diagnostic(path, f).to_string());
    } catch (const IoError& e) {
        throw IoError(path + ": " + e.what());
    } catch (const InputError& e) {  // a symbolic link loop
        throw IoError(e.what());
    }
}

RunFile read_run_file(const std::string& path)
{
    const QuietErrors quiet;
    if (const std::string reason = not_hdf5_reason(path); !reason.empty())
        throw InputError({Diagnostic{path, 0, "", reason}});
    try {
        return read_hdf5(path);
    } catch (const Failure& f) {
        if (f.truncated())
            throw InputError({Diagnostic{path, 0, "",
                                         "truncated file (shorter than its HDF5 header says: cut off while being "
                                         "written or copied?)"}});
        throw InputError({diagnostic(path, f)});
    }
}

}  // namespace cratersim::io
