// SPDX-License-Identifier: MIT
#include "pipeline/detail/sweep_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "core/errors.h"

namespace cratersim::pipeline::detail {

/// Shortest text that reads back as the same double ("0.559", not "0.55900000000000005").
std::string number_text(double v)
{
    char b[64];
    const auto r = std::to_chars(b, b + sizeof b, v);
    return std::string(b, r.ptr);
}

/// A scalar of the sweep file as TOML value text, or an error.
std::string value_text(const toml::node& n, const std::string& where)
{
    if (const auto* i = n.as_integer()) return std::to_string(i->get());
    if (const auto* d = n.as_floating_point()) {
        if (!std::isfinite(d->get())) throw InputError(where + ": not a finite number");
        return number_text(d->get());
    }
    if (const auto* b = n.as_boolean()) return b->get() ? "true" : "false";
    if (const auto* s = n.as_string()) {
        const std::string& t = s->get();
        if (t.find_first_of("\"\\\n\r") != std::string::npos)
            throw InputError(where + ": quotes, backslashes and line breaks are not allowed");
        return "\"" + t + "\"";
    }
    throw InputError(where + ": give a number, a string or true/false");
}

std::string at_line(const std::string& path, const toml::node& n)
{
    return path + ":" + std::to_string(n.source().begin.line);
}

/// "impact.alpha_deg" -> {"impact", "alpha_deg"}; checked.
std::pair<std::string, std::string> split_key(const std::string& key, const std::string& where)
{
    const auto dot = key.rfind('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == key.size())
        throw InputError(where + ": \"" + key + "\": give a scene key as section.key (e.g. \"impact.alpha_deg\")");
    if (key == "output.path")
        throw InputError(where + ": \"output.path\": the sweep names each case's run file itself");
    return {key.substr(0, dot), key.substr(dot + 1)};
}

/// An axis's values: a list, or { from, to, count } (count >= 2, evenly spaced, both ends in).
std::vector<std::string> axis_values(const std::string& key, const toml::node& n, const std::string& path,
                                     const std::string& section)
{
    const std::string where = at_line(path, n) + ": " + section + " \"" + key + "\"";
    std::vector<std::string> out;
    if (const auto* a = n.as_array()) {
        if (a->empty()) throw InputError(where + ": an empty list");
        for (const toml::node& v : *a) out.push_back(value_text(v, where));
        return out;
    }
    if (const auto* t = n.as_table()) {
        const auto from = (*t)["from"].value<double>(), to = (*t)["to"].value<double>();
        const auto count = (*t)["count"].value<std::int64_t>();
        for (const auto& [k, v] : *t)
            if (k != "from" && k != "to" && k != "count")
                throw InputError(where + ": unknown key \"" + std::string(k.str()) +
                                 "\" (a range has from, to, count)");
        if (!from || !to || !count || !std::isfinite(*from) || !std::isfinite(*to))
            throw InputError(where + ": a range needs from and to (numbers) and count (an integer)");
        if (*count < 2 || *count > 10000)
            throw InputError(where + ": count = " + std::to_string(*count) + ": give 2 to 10000");
        for (std::int64_t k = 0; k < *count; ++k)
            out.push_back(
                number_text(*from + (*to - *from) * static_cast<double>(k) / static_cast<double>(*count - 1)));
        return out;
    }
    return {value_text(n, where)};  // a single value: the same for every case
}

/// The keys of a table in the order they appear in the file (toml++ keeps them sorted).
std::vector<std::pair<std::string, const toml::node*>> in_file_order(const toml::table& t)
{
    std::vector<std::pair<std::string, const toml::node*>> v;
    for (const auto& [k, n] : t) v.emplace_back(std::string(k.str()), &n);
    std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
        const auto& sa = a.second->source().begin;
        const auto& sb = b.second->source().begin;
        return sa.line != sb.line ? sa.line < sb.line : sa.column < sb.column;
    });
    return v;
}

std::string csv_field(const std::string& s)
{
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
}

}  // namespace cratersim::pipeline::detail
