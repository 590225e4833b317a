// SPDX-License-Identifier: MIT
// The HDF5 table of a sweep summary: text round-trips field for field (numbers as their shortest
// text, empty numbers as NaN and back), the column types follow the fields, the table attributes
// are there, rows of the wrong length are refused and nothing is written.
#include <filesystem>

#include <hdf5.h>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "io/table.h"
#include "tests/support/test_support.h"

namespace cratersim::io {
namespace {

TextTable sample()
{
    TextTable t;
    t.columns = {"case", "alpha_deg", "fate", "d_eq_m", "sleeping"};
    t.rows = {{"case-0001", "45", "partial_burying", "0.004706300723633338", "true"},
              {"case-0002", "60", "", "", "false"},
              {"case-0003", "1e-300", "ricochet, \"quoted\"", "-2.5", "true"}};
    return t;
}

TEST(Table, RoundTripsEveryFieldAndTypesColumnsByTheirFields)
{
    testing::TempDir dir;
    const TextTable t = sample();
    EXPECT_FALSE(numeric_column(t, 0));
    EXPECT_TRUE(numeric_column(t, 1));
    EXPECT_FALSE(numeric_column(t, 2));
    EXPECT_TRUE(numeric_column(t, 3));  // an empty field is NaN
    EXPECT_FALSE(numeric_column(t, 4));
    const std::string path = dir.file("summary.h5");
    write_table_h5(path, "summary", t, "a test table");
    const TextTable back = read_table_h5(path, "summary");
    EXPECT_EQ(back.columns, t.columns);
    EXPECT_EQ(back.rows, t.rows);

    // Seen from HDF5 itself: a compound of float64 and strings, with the table attributes.
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t ds = H5Dopen2(f, "summary", H5P_DEFAULT);
    const hid_t type = H5Dget_type(ds);
    EXPECT_EQ(H5Tget_class(type), H5T_COMPOUND);
    EXPECT_EQ(H5Tget_member_class(type, 1), H5T_FLOAT);
    EXPECT_EQ(H5Tget_member_class(type, 2), H5T_STRING);
    for (const char* a : {"CLASS", "VERSION", "TITLE", "FIELD_0_NAME", "FIELD_4_NAME"})
        EXPECT_GT(H5Aexists(ds, a), 0) << a;
    H5Tclose(type);
    H5Dclose(ds);
    H5Fclose(f);
}

TEST(Table, RowsOfTheWrongLengthAreRefusedAndNothingIsWritten)
{
    testing::TempDir dir;
    TextTable t = sample();
    t.rows[1].pop_back();
    const std::string path = dir.file("summary.h5");
    EXPECT_THROW(write_table_h5(path, "summary", t, ""), InputError);
    EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Table, AFileThatIsNotATableIsRefusedNamingIt)
{
    testing::TempDir dir;
    const std::string path = dir.write("x.h5", "not hdf5");
    try {
        read_table_h5(path, "summary");
        FAIL() << "read";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace cratersim::io
