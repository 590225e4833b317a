// SPDX-License-Identifier: MIT
// GeoTIFF (GDAL) and PNG (OpenCV) readers and writers of elevation maps.
#include "morphology/dem_io.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "morphology/detail/stats.h"
#include "morphology/detail/text.h"

namespace cratersim::morphology {

namespace {

constexpr const char* kLevelKey = "CRATERSIM_REFERENCE_LEVEL_M";
constexpr const char* kPngKeyword = "cratersim";

/// Silences GDAL's stderr printing while alive; the last message goes into our exceptions.
struct QuietGdal {
    QuietGdal()
    {
        GDALAllRegister();
        CPLPushErrorHandler(CPLQuietErrorHandler);
        CPLErrorReset();
    }
    ~QuietGdal() { CPLPopErrorHandler(); }
    QuietGdal(const QuietGdal&) = delete;
    QuietGdal& operator=(const QuietGdal&) = delete;
    static std::string last() { return CPLGetLastErrorMsg(); }
};

float nan_f() { return std::numeric_limits<float>::quiet_NaN(); }

void check_map(const ElevationMap& map)
{
    if (map.rows <= 0 || map.cols <= 0 || map.elevation_m.size() != static_cast<std::size_t>(map.rows) * map.cols ||
        !(map.cell_size_m > 0))
        throw InputError("elevation map is empty or malformed: " + to_string(map));
}

void set_pixel_size(ElevationMap& map, const DemReadOptions& o, bool from_file, const std::string& path)
{
    if (o.pixel_size_m) {
        if (!(*o.pixel_size_m > 0)) throw InputError("pixel size must be positive");
        map.cell_size_m = *o.pixel_size_m;
        map.origin_x_m = map.origin_z_m = 0.0;
    } else if (!from_file) {
        throw InputError(path + ": the file gives no pixel size; pass it (--pixel-size M)");
    }
}

}  // namespace

void write_geotiff(const ElevationMap& map, const std::string& path)
{
    check_map(map);
    QuietGdal quiet;
    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
    if (!driver) throw IoError("GDAL has no GTiff driver");
    char** create_options = CSLSetNameValue(nullptr, "COMPRESS", "DEFLATE");
    GDALDataset* ds = driver->Create(path.c_str(), map.cols, map.rows, 1, GDT_Float32, create_options);
    CSLDestroy(create_options);
    if (!ds) throw IoError("cannot create " + path + ": " + QuietGdal::last());
    // North-up: the first raster row is the largest z.
    double gt[6] = {map.origin_x_m, map.cell_size_m, 0.0, map.origin_z_m + map.rows * map.cell_size_m, 0.0,
                    -map.cell_size_m};
    ds->SetGeoTransform(gt);
    OGRSpatialReference srs;
    srs.SetLocalCS("cratersim scene frame (x = impact direction, east; z = transverse, north; metres)");
    srs.SetLinearUnits(SRS_UL_METER, 1.0);
    char* wkt = nullptr;
    srs.exportToWkt(&wkt);
    ds->SetProjection(wkt);
    CPLFree(wkt);
    ds->SetMetadataItem(kLevelKey, detail::sformat("%.17g", map.reference_level_m).c_str());
    GDALRasterBand* band = ds->GetRasterBand(1);
    band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
    band->SetUnitType("m");
    band->SetDescription("elevation relative to the undisturbed surface");
    CPLErr err = CE_None;
    for (int r = 0; r < map.rows && err == CE_None; ++r) {
        auto* row = const_cast<float*>(&map.elevation_m[static_cast<std::size_t>(map.rows - 1 - r) * map.cols]);
        err = band->RasterIO(GF_Write, 0, r, map.cols, 1, row, map.cols, 1, GDT_Float32, 0, 0);
    }
    GDALClose(ds);
    if (err != CE_None) throw IoError("cannot write " + path + ": " + QuietGdal::last());
}

ElevationMap read_geotiff(const std::string& path, const DemReadOptions& options)
{
    QuietGdal quiet;
    GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
    if (!ds) throw IoError("cannot open " + path + ": " + QuietGdal::last());
    struct Closer {
        GDALDataset* d;
        ~Closer() { GDALClose(d); }
    } closer{ds};
    if (ds->GetRasterCount() < 1) throw IoError(path + ": no raster band");
    ElevationMap map;
    map.cols = ds->GetRasterXSize();
    map.rows = ds->GetRasterYSize();
    double gt[6];
    const bool has_gt = ds->GetGeoTransform(gt) == CE_None;
    bool flip = true;
    if (has_gt) {
        if (gt[2] != 0.0 || gt[4] != 0.0) throw InputError(path + ": rotated rasters are not supported; warp it first");
        if (std::abs(std::abs(gt[5]) - gt[1]) > 1e-9 * gt[1] || !(gt[1] > 0))
            throw InputError(detail::sformat("%s: pixels must be square (%g x %g)", path.c_str(), gt[1], gt[5]));
        map.cell_size_m = gt[1];
        map.origin_x_m = gt[0];
        flip = gt[5] < 0;
        map.origin_z_m = flip ? gt[3] + map.rows * gt[5] : gt[3];
    }
    set_pixel_size(map, options, has_gt, path);
    if (const char* level = ds->GetMetadataItem(kLevelKey)) map.reference_level_m = std::atof(level);

    GDALRasterBand* band = ds->GetRasterBand(1);
    int has_nodata = 0;
    const double nodata = band->GetNoDataValue(&has_nodata);
    int has_scale = 0, has_offset = 0;
    const double scale = band->GetScale(&has_scale), offset = band->GetOffset(&has_offset);
    map.elevation_m.assign(static_cast<std::size_t>(map.rows) * map.cols, 0.0f);
    std::vector<double> row(static_cast<std::size_t>(map.cols));
    for (int r = 0; r < map.rows; ++r) {
        if (band->RasterIO(GF_Read, 0, r, map.cols, 1, row.data(), map.cols, 1, GDT_Float64, 0, 0) != CE_None)
            throw IoError("cannot read " + path + ": " + QuietGdal::last());
        float* out = &map.elevation_m[static_cast<std::size_t>(flip ? map.rows - 1 - r : r) * map.cols];
        for (int c = 0; c < map.cols; ++c) {
            const double v = row[static_cast<std::size_t>(c)];
            const bool missing = std::isnan(v) || (has_nodata && v == nodata);
            out[c] = missing ? nan_f() : static_cast<float>(v * (has_scale ? scale : 1.0) + (has_offset ? offset : 0.0));
        }
    }
    return map;
}

namespace {

std::uint32_t crc32(const std::uint8_t* data, std::size_t n, std::uint32_t crc = 0)
{
    static const auto table = [] {
        std::array<std::uint32_t, 256> t{};
        for (std::uint32_t i = 0; i < 256; ++i) {
            std::uint32_t c = i;
            for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            t[i] = c;
        }
        return t;
    }();
    crc = ~crc;
    for (std::size_t i = 0; i < n; ++i) crc = table[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
    return ~crc;
}

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v)
{
    for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}

std::uint32_t get_u32(const std::uint8_t* p)
{
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}

/// Inserts a tEXt chunk right after IHDR (the PNG signature is 8 bytes, IHDR 25).
std::vector<std::uint8_t> with_text_chunk(const std::vector<std::uint8_t>& png, const std::string& keyword,
                                          const std::string& text)
{
    std::vector<std::uint8_t> chunk = {'t', 'E', 'X', 't'};
    chunk.insert(chunk.end(), keyword.begin(), keyword.end());
    chunk.push_back(0);
    chunk.insert(chunk.end(), text.begin(), text.end());
    std::vector<std::uint8_t> out(png.begin(), png.begin() + 33);
    put_u32(out, static_cast<std::uint32_t>(chunk.size() - 4));
    out.insert(out.end(), chunk.begin(), chunk.end());
    put_u32(out, crc32(chunk.data(), chunk.size()));
    out.insert(out.end(), png.begin() + 33, png.end());
    return out;
}

std::optional<std::string> find_text_chunk(const std::vector<std::uint8_t>& png, const std::string& keyword)
{
    std::size_t pos = 8;
    while (pos + 12 <= png.size()) {
        const std::uint32_t len = get_u32(&png[pos]);
        if (pos + 12 + len > png.size()) break;
        const std::string type(png.begin() + static_cast<std::ptrdiff_t>(pos + 4), png.begin() + static_cast<std::ptrdiff_t>(pos + 8));
        if (type == "tEXt") {
            const auto* d = &png[pos + 8];
            const std::string body(d, d + len);
            const std::size_t z = body.find('\0');
            if (z != std::string::npos && body.substr(0, z) == keyword) return body.substr(z + 1);
        }
        if (type == "IEND") break;
        pos += 12 + len;
    }
    return std::nullopt;
}

std::vector<std::uint8_t> read_bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError("cannot open " + path);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes)
{
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw IoError("cannot write " + path);
}

double text_value(const std::string& text, const std::string& key, double fallback)
{
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line))
        if (line.rfind(key + "=", 0) == 0) return std::atof(line.c_str() + key.size() + 1);
    return fallback;
}

}  // namespace

void write_png16(const ElevationMap& map, const std::string& path)
{
    check_map(map);
    auto [lo, hi] = detail::finite_range(map);
    if (!std::isfinite(lo)) lo = hi = 0.0f;
    const double scale = hi > lo ? (static_cast<double>(hi) - lo) / 65534.0 : 1e-9;
    const double offset = lo - scale;  // count 1 is the minimum
    cv::Mat img(map.rows, map.cols, CV_16U);
    for (int r = 0; r < map.rows; ++r)
        for (int c = 0; c < map.cols; ++c) {
            const float v = map.at(map.rows - 1 - r, c);
            img.at<std::uint16_t>(r, c) = std::isnan(v) ? 0
                : static_cast<std::uint16_t>(std::clamp(std::lround((v - offset) / scale), 1L, 65535L));
        }
    std::vector<std::uint8_t> png;
    if (!cv::imencode(".png", img, png)) throw IoError("cannot encode " + path);
    const std::string text = detail::sformat(
        "elevation_m = offset_m + scale_m * count; count 0 = no-data; row 0 = largest z (north)\n"
        "scale_m=%.17g\noffset_m=%.17g\ncell_size_m=%.17g\norigin_x_m=%.17g\norigin_z_m=%.17g\nreference_level_m=%.17g\n",
        scale, offset, map.cell_size_m, map.origin_x_m, map.origin_z_m, map.reference_level_m);
    write_bytes(path, with_text_chunk(png, kPngKeyword, text));
}

ElevationMap read_png16(const std::string& path, const DemReadOptions& options)
{
    const std::vector<std::uint8_t> bytes = read_bytes(path);
    const cv::Mat img = cv::imdecode(bytes, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
    if (img.empty()) throw IoError(path + ": not a readable PNG");
    cv::Mat counts;
    img.convertTo(counts, CV_64F);
    const std::optional<std::string> text = find_text_chunk(bytes, kPngKeyword);
    ElevationMap map;
    map.rows = img.rows;
    map.cols = img.cols;
    double scale = 0, offset = options.png_offset_m;
    if (text) {
        scale = text_value(*text, "scale_m", 0);
        offset = text_value(*text, "offset_m", 0);
        map.cell_size_m = text_value(*text, "cell_size_m", 0);
        map.origin_x_m = text_value(*text, "origin_x_m", 0);
        map.origin_z_m = text_value(*text, "origin_z_m", 0);
        map.reference_level_m = text_value(*text, "reference_level_m", 0);
    }
    if (options.png_scale_m) scale = *options.png_scale_m, offset = options.png_offset_m;
    if (!(scale > 0)) throw InputError(path + ": no elevation scale in the file; pass it (--z-scale M)");
    set_pixel_size(map, options, text && map.cell_size_m > 0, path);
    map.elevation_m.resize(static_cast<std::size_t>(map.rows) * map.cols);
    for (int r = 0; r < map.rows; ++r)
        for (int c = 0; c < map.cols; ++c) {
            const double n = counts.at<double>(map.rows - 1 - r, c);
            map.elevation_m[static_cast<std::size_t>(r) * map.cols + c] = n == 0 ? nan_f() : static_cast<float>(offset + scale * n);
        }
    return map;
}

ElevationMap read_dem(const std::string& path, const DemReadOptions& options)
{
    std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
    return ext == ".png" ? read_png16(path, options) : read_geotiff(path, options);
}

namespace {

/// Diverging colour at t in [-1, 1]: deep blue, light blue, white, tan, brown (BGR).
cv::Vec3b diverging(double t)
{
    static const std::array<cv::Vec3d, 5> anchors = {cv::Vec3d{97, 28, 5}, cv::Vec3d{222, 165, 67},
                                                     cv::Vec3d{247, 247, 247}, cv::Vec3d{96, 180, 223},
                                                     cv::Vec3d{10, 60, 140}};
    const double f = (std::clamp(t, -1.0, 1.0) + 1.0) * 2.0;
    const int i = std::min(3, static_cast<int>(f));
    const cv::Vec3d c = anchors[static_cast<std::size_t>(i)] * (1.0 - (f - i)) + anchors[static_cast<std::size_t>(i) + 1] * (f - i);
    return {cv::saturate_cast<std::uint8_t>(c[0]), cv::saturate_cast<std::uint8_t>(c[1]), cv::saturate_cast<std::uint8_t>(c[2])};
}

}  // namespace

void write_color_png(const ElevationMap& map, const std::string& path, const std::vector<PlanePoint>& outline)
{
    check_map(map);
    auto [lo, hi] = detail::finite_range(map);
    const double vmax = std::isfinite(lo) ? std::max({std::abs(static_cast<double>(lo)), std::abs(static_cast<double>(hi)), 1e-9}) : 1e-9;
    const int f = std::clamp(640 / std::max(map.rows, map.cols), 1, 8);
    const int h = map.rows * f, w = map.cols * f, bar = 130, pad = 20;
    cv::Mat img(std::max(h, 240) + 2 * pad, w + bar + 2 * pad, CV_8UC3, cv::Scalar(255, 255, 255));
    for (int r = 0; r < h; ++r)
        for (int c = 0; c < w; ++c) {
            const float v = map.at(map.rows - 1 - r / f, c / f);
            img.at<cv::Vec3b>(r + pad, c + pad) = std::isnan(v) ? cv::Vec3b(150, 150, 150) : diverging(v / vmax);
        }
    if (outline.size() >= 2) {
        std::vector<cv::Point> pts;
        for (const auto& q : outline)
            pts.emplace_back(static_cast<int>(std::lround(pad + (q.x_m - map.origin_x_m) / map.cell_size_m * f)),
                             static_cast<int>(std::lround(pad + h - (q.z_m - map.origin_z_m) / map.cell_size_m * f)));
        cv::polylines(img, pts, true, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    // Colour bar, top = +vmax.
    const int bx = w + 2 * pad, by = pad + 20, bh = std::max(h, 240) - 40, bw = 22;
    for (int r = 0; r < bh; ++r)
        cv::line(img, {bx, by + r}, {bx + bw, by + r}, cv::Scalar(diverging(1.0 - 2.0 * r / (bh - 1))), 1);
    cv::rectangle(img, {bx, by}, {bx + bw, by + bh - 1}, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, "elevation (mm)", {bx - 10, pad + 8}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    for (int k = 0; k <= 4; ++k) {
        const int y = by + static_cast<int>(std::lround((bh - 1) * k / 4.0));
        const double mm = 1e3 * vmax * (1.0 - k / 2.0);
        cv::line(img, {bx + bw, y}, {bx + bw + 5, y}, cv::Scalar(0, 0, 0), 1);
        cv::putText(img, detail::sformat("%+.2f", mm), {bx + bw + 8, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.42,
                    cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    cv::putText(img, detail::sformat("cell %.3g mm", map.cell_size_m * 1e3), {bx - 10, by + bh + 16},
                cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    bool ok = false;
    try {
        ok = cv::imwrite(path, img);
    } catch (const cv::Exception& e) {
        throw IoError("cannot write " + path + ": " + e.what());
    }
    if (!ok) throw IoError("cannot write " + path);
}

}  // namespace cratersim::morphology
