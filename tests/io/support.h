// SPDX-License-Identifier: MIT
// Shared by the io tests: a scratch folder per test, deterministic sample runs, and raw HDF5
// edits that damage or alter a written run file the way other tools or accidents would.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "io/run_file.h"
#include "tests/support/test_support.h"

namespace cratersim::test {

/// `n` grains with deterministic values (fixed seed), including negative zero and subnormal
/// numbers, of two materials whose names hold a quote and a backslash.
GrainField sample_grains(std::size_t n, double time_s, std::uint64_t seed);

/// A run with every optional part present: bed, final grains, three snapshots (one empty),
/// trajectory, elevation map with no-data cells, crater metrics and class, fate, run metrics
/// and notes. Strings hold quotes and backslashes.
io::RunFile sample_run();

/// The whole file as bytes.
std::string read_bytes(const std::string& path);

/// Raw HDF5 edits of a written file (no cratersim code involved).
void create_plain_hdf5(const std::string& path);
void set_root_int_attribute(const std::string& path, const std::string& name, std::int64_t value);
void set_root_string_attribute(const std::string& path, const std::string& name, const std::string& value);
void delete_object(const std::string& path, const std::string& object);
/// Replaces an existing attribute by a double (it moves to the end of the creation order).
void set_double_attribute(const std::string& path, const std::string& object, const std::string& name, double value);
/// Overwrites element `index` (row-major) of a numeric dataset, as an editing tool would (chunk
/// checksums recomputed).
void set_dataset_element(const std::string& path, const std::string& dataset, std::uint64_t index, double value);
/// Replaces a dataset by a chunked one of `rows` values of which no chunk was ever written (as a
/// damaged shape would claim).
void replace_with_unwritten_dataset(const std::string& path, const std::string& dataset, std::uint64_t rows);
/// How a text attribute and its object's attributes are stored.
struct StringAndHeapStorage {
    bool variable_length = false;  ///< in the global heap (no checksum)
    std::uint64_t attribute_heap_bytes = 0;  ///< dense attribute storage (fractal heap); 0: compact
};
StringAndHeapStorage text_storage(const std::string& path, const std::string& object, const std::string& name);
void delete_attribute(const std::string& path, const std::string& object, const std::string& name);

/// Raw HDF5 queries: a double attribute on the object at `object`, and the storage of a dataset.
double read_double_attribute_raw(const std::string& path, const std::string& object, const std::string& name);
struct DatasetStorage {
    bool chunked = false;
    bool shuffle = false;
    bool deflate = false;
    bool checksum = false;
};
DatasetStorage dataset_storage(const std::string& path, const std::string& dataset);
/// File offset and size in bytes of the first chunk of a chunked dataset.
std::pair<std::uint64_t, std::uint64_t> first_chunk(const std::string& path, const std::string& dataset);

}  // namespace cratersim::test
