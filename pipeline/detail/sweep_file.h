// SPDX-License-Identifier: MIT
// The values of sweep and study files (TOML), shared by pipeline/sweep.cpp and pipeline/study.cpp.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <toml++/toml.h>

namespace cratersim::pipeline::detail {

/// Shortest text that reads back as the same double ("0.559", not "0.55900000000000005").
std::string number_text(double v);

/// A scalar of the file as TOML value text, or an InputError starting with `where`.
std::string value_text(const toml::node& n, const std::string& where);

/// "FILE:LINE" of a node.
std::string at_line(const std::string& path, const toml::node& n);

/// "impact.alpha_deg" -> {"impact", "alpha_deg"}; checked (output.path is refused: the sweep names
/// each case's run file).
std::pair<std::string, std::string> split_key(const std::string& key, const std::string& where);

/// An axis's values: a list, or { from, to, count } (count >= 2, evenly spaced, both ends in), or
/// one value. `section` names the table in messages ("[axes]").
std::vector<std::string> axis_values(const std::string& key, const toml::node& n, const std::string& path,
                                     const std::string& section = "[axes]");

/// A CSV field (RFC 4180): quoted, with "" for ", when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& s);

/// The keys of a table in the order they appear in the file (toml++ keeps them sorted).
std::vector<std::pair<std::string, const toml::node*>> in_file_order(const toml::table& t);

}  // namespace cratersim::pipeline::detail
