// SPDX-License-Identifier: MIT
// 8-bit RGB images, PNG output, and perceptually uniform colour maps.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cratersim::render {

using Rgb = std::array<std::uint8_t, 3>;

/// An RGB image, 3 bytes per pixel, row 0 at the top.
struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgb;

    Image() = default;
    Image(int w, int h, Rgb fill = {255, 255, 255});
    Rgb pixel(int x, int y) const;
    void set(int x, int y, Rgb c);
};

/// Writes `image` as PNG, atomically (temporary name, then rename). \throws IoError.
void write_png(const std::string& path, const Image& image);

/// Reads an 8-bit PNG (for tests and overlays). \throws IoError.
Image read_png(const std::string& path);

/// A 256-entry colour map.
class ColorMap {
public:
    /// viridis (perceptually uniform, colour-blind safe): the default for elevation.
    static ColorMap viridis();
    /// cividis (perceptually uniform, optimised for colour-vision deficiency).
    static ColorMap cividis();

    /// Colour at t in [0, 1] (clamped), nearest of the 256 entries.
    Rgb at(double t) const;
    const std::array<Rgb, 256>& table() const { return table_; }
    const std::string& name() const { return name_; }

private:
    std::array<Rgb, 256> table_{};
    std::string name_;
};

}  // namespace cratersim::render
