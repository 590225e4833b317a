// SPDX-License-Identifier: MIT
// Results of a command as an ordered tree of named values, printed either as aligned text for a
// person or as one JSON object for scripts (`--json`). Keys are snake_case with SI unit suffixes.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace cratersim {

class Report {
public:
    /// One value: a number, an integer, a flag, text, a list of numbers or a nested report.
    using Value = std::variant<double, std::int64_t, bool, std::string, std::vector<double>, std::unique_ptr<Report>>;
    using Entry = std::pair<std::string, Value>;

    Report& add(const std::string& key, double value);
    Report& add(const std::string& key, std::int64_t value);
    Report& add(const std::string& key, int value) { return add(key, static_cast<std::int64_t>(value)); }
    Report& add(const std::string& key, bool value);
    Report& add(const std::string& key, const std::string& value);
    Report& add(const std::string& key, const char* value) { return add(key, std::string(value)); }
    Report& add(const std::string& key, const std::vector<double>& values);
    /// A nested object; the returned reference stays valid while this report lives.
    Report& child(const std::string& key);
    /// Moves every entry of `other` to the end of this report, in order.
    Report& append(Report&& other);

    /// The entries in the order they were added (read-only), for writers of other formats.
    const std::vector<Entry>& entries() const { return entries_; }

    /// One JSON object (RFC 8259); non-finite numbers become null.
    std::string to_json() const;
    /// Indented `key: value` lines.
    std::string to_text() const;

private:
    void json(std::string& out, int indent) const;
    void text(std::string& out, int indent) const;
    std::vector<Entry> entries_;
};

}  // namespace cratersim
