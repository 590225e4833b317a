// SPDX-License-Identifier: MIT
// Checkpoint files: header, payload, CRC-32, atomic write.
#include "io/checkpoint.h"

#include <cstring>
#include <fstream>
#include <iterator>

#include <sys/stat.h>
#include <zlib.h>

#include "core/capacity.h"
#include "core/errors.h"
#include "core/input_file.h"
#include "io/detail/atomic_file.h"

namespace cratersim::io {

namespace {

constexpr char kMagic[16] = {'c', 'r', 'a', 't', 'e', 'r', 's', 'i', 'm', '-', 'c', 'k', 'p', 't', '\n', '\0'};

void put(std::string& out, const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); }
template <class T>
void put(std::string& out, T v)
{
    put(out, &v, sizeof v);
}
void put_string(std::string& out, const std::string& s)
{
    put(out, static_cast<std::uint64_t>(s.size()));
    out += s;
}

std::uint32_t crc(const char* p, std::size_t n)
{
    uLong c = crc32(0L, Z_NULL, 0);
    while (n > 0) {
        const auto chunk = static_cast<uInt>(std::min<std::size_t>(n, 1u << 30));
        c = crc32(c, reinterpret_cast<const Bytef*>(p), chunk);
        p += chunk;
        n -= chunk;
    }
    return static_cast<std::uint32_t>(c);
}

class Cursor {
public:
    Cursor(const std::string& data, std::size_t end, const std::string& path) : d_(data), end_(end), path_(path) {}
    void get(void* out, std::size_t n)
    {
        if (n > end_ - pos_) throw InputError(path_ + ": checkpoint is truncated");
        std::memcpy(out, d_.data() + pos_, n);
        pos_ += n;
    }
    template <class T>
    T get()
    {
        T v{};
        get(&v, sizeof v);
        return v;
    }
    std::string get_string()
    {
        const auto n = get<std::uint64_t>();
        if (n > end_ - pos_) throw InputError(path_ + ": checkpoint is truncated");
        std::string s = d_.substr(pos_, static_cast<std::size_t>(n));
        pos_ += static_cast<std::size_t>(n);
        return s;
    }
    std::size_t pos() const { return pos_; }

private:
    const std::string& d_;
    std::size_t end_, pos_ = 0;
    const std::string& path_;
};

}  // namespace

std::string checkpoint_path(const std::string& run_path) { return run_path + ".checkpoint"; }

void write_checkpoint(const std::string& path, const Checkpoint& c)
{
    std::string out;
    out.reserve(c.payload.size() + c.scene_toml.size() + 256);
    put(out, kMagic, sizeof kMagic);
    put(out, kCheckpointFormatVersion);
    put_string(out, c.program_version);
    put_string(out, c.git_hash);
    put_string(out, c.scene_toml);
    put(out, static_cast<std::int32_t>(c.threads));
    put(out, c.wall_time_s);
    put(out, static_cast<std::uint64_t>(c.payload.size()));
    put(out, c.payload.data(), c.payload.size());
    put(out, crc(out.data(), out.size()));
    io::detail::AtomicFile file(path);
    try {
        io::detail::write_text_file(file.temp_path(), out);
        file.commit();
    } catch (const IoError& e) {
        throw IoError("checkpoint " + path + ": " + e.what());
    }
}

Checkpoint read_checkpoint(const std::string& path)
{
    const std::string reason = unreadable_reason(path);
    if (reason == "no such file") throw InputError(path + ": no such checkpoint (nothing to resume)");
    if (reason == "is a folder, not a file") throw InputError(path + ": is a folder, not a checkpoint");
    // A regular file only (not /dev/zero or a FIFO), no larger than the memory to hold it.
    const std::string data = read_input_file(path, available_memory_bytes(), "checkpoint");
    if (data.size() < sizeof kMagic || std::memcmp(data.data(), kMagic, sizeof kMagic) != 0)
        throw InputError(path + ": not a cratersim checkpoint");
    if (data.size() < sizeof kMagic + sizeof(std::uint32_t) * 2) throw InputError(path + ": checkpoint is truncated");
    Cursor cur(data, data.size() - sizeof(std::uint32_t), path);
    char magic[sizeof kMagic];
    cur.get(magic, sizeof magic);
    const auto version = cur.get<std::uint32_t>();
    if (version != kCheckpointFormatVersion)
        throw InputError(path + ": checkpoint format version " + std::to_string(version) + ", this program reads " +
                         std::to_string(kCheckpointFormatVersion));
    Checkpoint c;
    c.program_version = cur.get_string();
    c.git_hash = cur.get_string();
    c.scene_toml = cur.get_string();
    c.threads = cur.get<std::int32_t>();
    c.wall_time_s = cur.get<double>();
    const auto n = cur.get<std::uint64_t>();
    if (n != data.size() - sizeof(std::uint32_t) - cur.pos())
        throw InputError(path + ": checkpoint is truncated (payload of " + std::to_string(n) + " bytes announced, " +
                         std::to_string(data.size() - sizeof(std::uint32_t) - cur.pos()) + " present)");
    std::uint32_t stored = 0;
    std::memcpy(&stored, data.data() + data.size() - sizeof stored, sizeof stored);
    if (stored != crc(data.data(), data.size() - sizeof stored))
        throw InputError(path + ": checkpoint is corrupt (CRC-32 mismatch)");
    c.payload.resize(static_cast<std::size_t>(n));
    cur.get(c.payload.data(), c.payload.size());
    return c;
}

}  // namespace cratersim::io
