// SPDX-License-Identifier: MIT
// Image storage, PNG I/O through OpenCV's imgcodecs, and colour maps taken from OpenCV's tables.
#include "render/image.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "core/output_file.h"

namespace cratersim::render {

Image::Image(int w, int h, Rgb fill) : width(w), height(h), rgb(static_cast<std::size_t>(w) * h * 3)
{
    for (std::size_t i = 0; i < rgb.size(); i += 3) {
        rgb[i] = fill[0];
        rgb[i + 1] = fill[1];
        rgb[i + 2] = fill[2];
    }
}

Rgb Image::pixel(int x, int y) const
{
    const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

void Image::set(int x, int y, Rgb c)
{
    const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
    rgb[i] = c[0];
    rgb[i + 1] = c[1];
    rgb[i + 2] = c[2];
}

void write_png(const std::string& path, const Image& image)
{
    if (image.width <= 0 || image.height <= 0) throw IoError("cannot write an empty image to '" + path + "'");
    cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    std::vector<std::uint8_t> png;
    bool ok = false;
    try {
        ok = cv::imencode(".png", bgr, png);
    } catch (const cv::Exception& e) {
        throw IoError("cannot encode PNG '" + path + "': " + e.what());
    }
    if (!ok) throw IoError("cannot encode PNG '" + path + "'");
    // Through a temporary beside it (removed on interruption), links followed, mode kept; the
    // error names the system's reason.
    try {
        write_text_atomically(path, std::string(png.begin(), png.end()));
    } catch (const InputError& e) {  // a symbolic link loop
        throw IoError("cannot write PNG '" + path + "': " + e.what());
    }
}

Image read_png(const std::string& path)
{
    const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
    if (bgr.empty()) throw IoError("cannot read image '" + path + "'");
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    Image img(rgb.cols, rgb.rows);
    for (int y = 0; y < rgb.rows; ++y)
        std::copy_n(rgb.ptr<std::uint8_t>(y), rgb.cols * 3,
                    img.rgb.data() + static_cast<std::size_t>(y) * rgb.cols * 3);
    return img;
}

namespace {
// OpenCV ships matplotlib's perceptually uniform maps; sample them once into a table.
void from_opencv(int map, std::array<Rgb, 256>& table)
{
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
    cv::Mat bgr;
    cv::applyColorMap(ramp, bgr, map);
    for (int i = 0; i < 256; ++i) {
        const cv::Vec3b c = bgr.at<cv::Vec3b>(0, i);
        table[static_cast<std::size_t>(i)] = {c[2], c[1], c[0]};
    }
}
}  // namespace

ColorMap ColorMap::viridis()
{
    ColorMap m;
    from_opencv(cv::COLORMAP_VIRIDIS, m.table_);
    m.name_ = "viridis";
    return m;
}

ColorMap ColorMap::cividis()
{
    ColorMap m;
    from_opencv(cv::COLORMAP_CIVIDIS, m.table_);
    m.name_ = "cividis";
    return m;
}

Rgb ColorMap::at(double t) const
{
    if (!(t >= 0.0)) t = 0.0;  // NaN too
    if (t > 1.0) t = 1.0;
    return table_[static_cast<std::size_t>(std::lround(t * 255.0))];
}

}  // namespace cratersim::render
