// SPDX-License-Identifier: MIT
// Text and JSON rendering of a Report.
#include "core/report.h"

#include <cmath>
#include <cstdio>

#include "core/format.h"

namespace cratersim {

Report& Report::add(const std::string& key, double value)
{
    entries_.emplace_back(key, value);
    return *this;
}
Report& Report::add(const std::string& key, std::int64_t value)
{
    entries_.emplace_back(key, value);
    return *this;
}
Report& Report::add(const std::string& key, bool value)
{
    entries_.emplace_back(key, value);
    return *this;
}
Report& Report::add(const std::string& key, const std::string& value)
{
    entries_.emplace_back(key, value);
    return *this;
}
Report& Report::add(const std::string& key, const std::vector<double>& values)
{
    entries_.emplace_back(key, values);
    return *this;
}

Report& Report::child(const std::string& key)
{
    entries_.emplace_back(key, std::make_unique<Report>());
    return *std::get<std::unique_ptr<Report>>(entries_.back().second);
}

Report& Report::append(Report&& other)
{
    for (auto& entry : other.entries_) entries_.push_back(std::move(entry));
    other.entries_.clear();
    return *this;
}

namespace {

std::string json_string(const std::string& s)
{
    std::string out = "\"";
    for (unsigned char c : s) {
        switch (c) {
            case '"': out += "\\\""; break;
            case '\\': out += "\\\\"; break;
            case '\n': out += "\\n"; break;
            case '\t': out += "\\t"; break;
            case '\r': out += "\\r"; break;
            default:
                if (c < 0x20) {
                    char buf[8];
                    std::snprintf(buf, sizeof buf, "\\u%04x", c);
                    out += buf;
                } else {
                    out += static_cast<char>(c);
                }
        }
    }
    return out + "\"";
}

std::string json_number(double v) { return std::isfinite(v) ? format_number(v) : "null"; }

}  // namespace

void Report::json(std::string& out, int indent) const
{
    const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
    out += "{";
    bool first = true;
    for (const auto& [key, value] : entries_) {
        out += first ? "\n" : ",\n";
        first = false;
        out += pad + json_string(key) + ": ";
        std::visit(
            [&](const auto& v) {
                using T = std::decay_t<decltype(v)>;
                if constexpr (std::is_same_v<T, double>) out += json_number(v);
                else if constexpr (std::is_same_v<T, std::int64_t>) out += std::to_string(v);
                else if constexpr (std::is_same_v<T, bool>) out += v ? "true" : "false";
                else if constexpr (std::is_same_v<T, std::string>) out += json_string(v);
                else if constexpr (std::is_same_v<T, std::vector<double>>) {
                    out += "[";
                    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + json_number(v[i]);
                    out += "]";
                } else {
                    v->json(out, indent + 2);
                }
            },
            value);
    }
    out += first ? "}" : "\n" + std::string(static_cast<std::size_t>(indent), ' ') + "}";
}

void Report::text(std::string& out, int indent) const
{
    const std::string pad(static_cast<std::size_t>(indent), ' ');
    for (const auto& [key, value] : entries_) {
        if (const auto* sub = std::get_if<std::unique_ptr<Report>>(&value)) {
            out += pad + key + ":\n";
            (*sub)->text(out, indent + 2);
            continue;
        }
        out += pad + key + ": ";
        std::visit(
            [&](const auto& v) {
                using T = std::decay_t<decltype(v)>;
                if constexpr (std::is_same_v<T, double>) out += format_sig(v, 6);
                else if constexpr (std::is_same_v<T, std::int64_t>) out += std::to_string(v);
                else if constexpr (std::is_same_v<T, bool>) out += v ? "yes" : "no";
                else if constexpr (std::is_same_v<T, std::string>) out += v;
                else if constexpr (std::is_same_v<T, std::vector<double>>) {
                    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? " " : "") + format_sig(v[i], 6);
                }
            },
            value);
        out += "\n";
    }
}

std::string Report::to_json() const
{
    std::string out;
    json(out, 0);
    return out + "\n";
}

std::string Report::to_text() const
{
    std::string out;
    text(out, 0);
    return out;
}

}  // namespace cratersim
