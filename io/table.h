// SPDX-License-Identifier: MIT
// A table of text fields (a sweep summary: a header and rows) as an HDF5 table: one compound
// dataset, a float64 field per numeric column and a fixed-length string field per other column,
// with the attributes of the HDF5 table specification (CLASS = "TABLE", VERSION, TITLE,
// FIELD_k_NAME), so that h5py, PyTables, pandas (through h5py) and h5dump read it as a table.
#pragma once

#include <string>
#include <vector>

namespace cratersim::io {

struct TextTable {
    std::vector<std::string> columns;
    std::vector<std::vector<std::string>> rows;  ///< each as long as `columns`
};

/// Whether every non-empty field of column `c` reads whole as a finite or NaN number (empty
/// fields are NaN): such a column is stored as float64.
bool numeric_column(const TextTable& table, std::size_t c);

/// Writes `table` to `path` as the dataset `/name` (the file replaced whole, through a temporary).
/// \throws IoError naming the file; InputError for rows of the wrong length.
void write_table_h5(const std::string& path, const std::string& name, const TextTable& table, const std::string& title);

/// Reads a table written by write_table_h5: numbers as their shortest round-trip text, NaN as an
/// empty field. \throws InputError naming the file when it is not such a table.
TextTable read_table_h5(const std::string& path, const std::string& name);

}  // namespace cratersim::io
