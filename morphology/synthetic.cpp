// SPDX-License-Identifier: MIT
// Analytic star-shaped bowls with rims and grain-scale roughness, and their exact metrics.
#include "morphology/synthetic.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/errors.h"
#include "morphology/detail/polygon.h"

namespace cratersim::morphology {

namespace {

double ellipse_half_width(double q, double u) { return q * std::sqrt(std::max(0.0, 1.0 - u * u)); }

double drop_half_width(double q, double m, double u)
{
    return ellipse_half_width(q, u) * std::pow(std::max(0.0, (1.0 - u) / 2.0), m / 2.0);
}

double tadpole_half_width(double rho, double tau, double u)
{
    // Head: circle of radius rho centred at u = -1 + rho. Tail: ellipse from u = -1 + rho/2 to 1, so
    // that the head centre lies inside both pieces and the union is star-shaped about it.
    const double uh = -1.0 + rho, a = uh - rho / 2.0, c = 0.5 * (a + 1.0), l = 0.5 * (1.0 - a);
    const double head = std::sqrt(std::max(0.0, rho * rho - (u - uh) * (u - uh)));
    const double tail = tau * std::sqrt(std::max(0.0, 1.0 - (u - c) * (u - c) / (l * l)));
    return std::max(head, tail);
}

/// Head circle of radius r centred at u = -1 + r; the tangents from the apex (u = 1) touch it at
/// u_t = u_c + r sin(beta); length r + r / sin(beta) = 2 fixes r.
double pointed_drop_half_width(double half_angle_deg, double u)
{
    const double beta = half_angle_deg * M_PI / 180.0, sb = std::sin(beta);
    const double r = 2.0 / (1.0 + 1.0 / sb), uc = -1.0 + r, ut = uc + r * sb;
    if (u <= ut) return std::sqrt(std::max(0.0, r * r - (u - uc) * (u - uc)));
    return std::max(0.0, (1.0 - u) * std::tan(beta));
}

}  // namespace

double OutlineShape::half_width(double u) const
{
    if (u < -1.0 || u > 1.0) return 0.0;
    switch (family) {
        case OutlineFamily::Ellipse: return ellipse_half_width(q, u);
        case OutlineFamily::Drop: return drop_half_width(q, m, u);
        case OutlineFamily::Tadpole: return tadpole_half_width(rho, tau, u);
        case OutlineFamily::Blend:
            return (1.0 - lambda) * drop_half_width(q, m, u) + lambda * tadpole_half_width(rho, tau, u);
        case OutlineFamily::PointedDrop: return pointed_drop_half_width(half_angle_deg, u);
    }
    return 0.0;
}

double OutlineShape::star_u() const
{
    if (family == OutlineFamily::Ellipse) return 0.0;
    if (family == OutlineFamily::PointedDrop) {  // the head's centre
        const double sb = std::sin(half_angle_deg * M_PI / 180.0);
        return -1.0 + 2.0 / (1.0 + 1.0 / sb);
    }
    return -0.5;
}

namespace {

/// R(theta) from the star centre, half-lengths, tabulated on `n` equal angles.
class PolarTable {
public:
    PolarTable(const OutlineShape& s, int n) : radius_(static_cast<std::size_t>(n) + 1)
    {
        const double u0 = s.star_u();
        if (s.half_width(u0) <= 0.0) throw InputError("synthetic outline: star centre outside the shape");
        const auto inside = [&](double r, double c, double sn) {
            const double u = u0 + r * c, v = r * sn;
            const double h = s.half_width(u);
            return h > 0.0 && std::abs(v) <= h;
        };
        for (int k = 0; k < n; ++k) {
            const double th = 2.0 * M_PI * k / n, c = std::cos(th), sn = std::sin(th);
            double lo = 0.0, hi = 0.01;
            while (inside(hi, c, sn) && hi < 4.0) lo = hi, hi += 0.01;
            for (int it = 0; it < 40; ++it) {
                const double mid = 0.5 * (lo + hi);
                (inside(mid, c, sn) ? lo : hi) = mid;
            }
            radius_[static_cast<std::size_t>(k)] = 0.5 * (lo + hi);
        }
        radius_.back() = radius_.front();
    }
    double operator()(double theta) const
    {
        const double n = static_cast<double>(radius_.size() - 1);
        double f = theta / (2.0 * M_PI) * n;
        if (f < 0) f += n;
        const auto i = std::min(static_cast<std::size_t>(f), radius_.size() - 2);
        const double w = f - static_cast<double>(i);
        return (1.0 - w) * radius_[i] + w * radius_[i + 1];
    }
    std::size_t size() const { return radius_.size() - 1; }
    double at(std::size_t k) const { return radius_[k]; }

private:
    std::vector<double> radius_;
};

std::uint32_t hash3(std::int64_t i, std::int64_t k, std::uint32_t seed)
{
    auto h = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
             static_cast<std::uint64_t>(k) * 0xC2B2AE3D27D4EB4Full ^
             (static_cast<std::uint64_t>(seed) + 0x165667B19E3779F9ull);
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ull;
    h ^= h >> 33;
    return static_cast<std::uint32_t>(h);
}

/// Value noise in [-1, 1] on a unit lattice, smoothstep-interpolated.
double value_noise(double x, double z, std::uint32_t seed)
{
    const double fx = std::floor(x), fz = std::floor(z);
    const auto ix = static_cast<std::int64_t>(fx), iz = static_cast<std::int64_t>(fz);
    const auto val = [&](std::int64_t a, std::int64_t b) { return hash3(a, b, seed) / 2147483647.5 - 1.0; };
    const auto smooth = [](double t) { return t * t * (3.0 - 2.0 * t); };
    const double tx = smooth(x - fx), tz = smooth(z - fz);
    const double a = val(ix, iz) + tx * (val(ix + 1, iz) - val(ix, iz));
    const double b = val(ix, iz + 1) + tx * (val(ix + 1, iz + 1) - val(ix, iz + 1));
    return a + tz * (b - a);
}

void check(const SyntheticCrater& c)
{
    if (!(c.length_m > 0) || !(c.depth_m > 0) || !(c.grain_diameter_m > 0) || !(c.map_size_factor > 1.0) ||
        c.rim_width <= 0 || c.cell_size_m < 0 ||
        (c.shape.family == OutlineFamily::PointedDrop && !(c.shape.half_angle_deg > 0 && c.shape.half_angle_deg < 90)))
        throw InputError(
            "synthetic crater: length, depth, grain diameter and rim width must be positive, "
            "map_size_factor above 1, a pointed drop's half-angle in (0, 90) degrees");
}

}  // namespace

ElevationMap render_synthetic(const SyntheticCrater& c)
{
    check(c);
    const double cell = c.cell_size_m > 0 ? c.cell_size_m : c.grain_diameter_m / 4.0;
    const double side = c.map_size_factor * c.length_m;
    ElevationMap map;
    map.cols = map.rows = static_cast<int>(std::ceil(side / cell));
    map.cell_size_m = cell;
    map.origin_x_m = map.origin_z_m = -0.5 * map.cols * cell;
    map.elevation_m.resize(static_cast<std::size_t>(map.rows) * map.cols);

    const PolarTable table(c.shape, 4096);
    const double half = 0.5 * c.length_m, u0 = c.shape.star_u();
    const double cr = std::cos(c.rotation_rad), sr = std::sin(c.rotation_rad);
    for (int row = 0; row < map.rows; ++row) {
        for (int col = 0; col < map.cols; ++col) {
            const PlanePoint p = cell_centre(map, row, col);
            const double dx = p.x_m - c.centre_x_m, dz = p.z_m - c.centre_z_m;
            const double u = (dx * cr + dz * sr) / half - u0, v = (-dx * sr + dz * cr) / half;
            const double rho = std::hypot(u, v) / table(std::atan2(v, u));
            double h;
            if (rho < 1.0) {
                h = -c.depth_m * (1.0 - rho * rho);
            } else {
                const double s = (rho - 1.0) / c.rim_width, g = s * std::exp(1.0 - s);
                h = c.rim_height_m * g * g;
            }
            if (c.noise_m > 0)
                h += c.noise_m * value_noise(p.x_m / c.grain_diameter_m, p.z_m / c.grain_diameter_m, c.noise_seed);
            map.elevation_m[static_cast<std::size_t>(row) * map.cols + col] = static_cast<float>(h + c.base_level_m);
        }
    }
    return map;
}

AnalyticMetrics analytic_metrics(const SyntheticCrater& c, double threshold_m)
{
    check(c);
    AnalyticMetrics out;
    if (!(threshold_m < c.depth_m)) return out;  // nothing is deeper than the threshold
    const double k = std::sqrt(1.0 - threshold_m / c.depth_m);
    const PolarTable table(c.shape, 8192);
    const double half = 0.5 * c.length_m, u0 = c.shape.star_u();
    const double cr = std::cos(c.rotation_rad), sr = std::sin(c.rotation_rad);
    detail::Polygon full, cut;
    for (std::size_t i = 0; i < table.size(); ++i) {
        const double th = 2.0 * M_PI * static_cast<double>(i) / static_cast<double>(table.size());
        for (const double scale : {1.0, k}) {
            const double u = u0 + scale * table.at(i) * std::cos(th), v = scale * table.at(i) * std::sin(th);
            const PlanePoint p{c.centre_x_m + half * (u * cr - v * sr), c.centre_z_m + half * (u * sr + v * cr)};
            (scale == 1.0 ? full : cut).push_back(p);
        }
    }
    const detail::PolygonMoments m = detail::polygon_moments(cut);
    const detail::EquivalentEllipse e = detail::equivalent_ellipse(m);
    out.area_m2 = m.area_m2;
    out.perimeter_m = detail::polygon_perimeter(cut);
    out.d_eq_m = 4.0 * out.area_m2 / out.perimeter_m;
    const auto [x0, x1] = detail::projection_range(cut, 1.0, 0.0);
    const auto [z0, z1] = detail::projection_range(cut, 0.0, 1.0);
    out.l_x_m = x1 - x0;
    out.l_z_m = z1 - z0;
    out.max_depth_m = c.depth_m;
    // Integral of H (1 - rho^2) over rho < k along every ray: 2 A H (k^2/2 - k^4/4), A the full outline's area.
    out.volume_m3 = 2.0 * detail::polygon_moments(full).area_m2 * c.depth_m * (k * k / 2.0 - k * k * k * k / 4.0);
    out.rim_height_m = c.rim_height_m;
    out.centroid_x_m = m.centroid_x_m;
    out.centroid_z_m = m.centroid_z_m;
    out.semi_major_m = e.semi_major_m;
    out.semi_minor_m = e.semi_minor_m;
    return out;
}

GrainField deposit_grains(const DepositedBed& bed)
{
    constexpr int kDepositTries = 8;
    const double h = bed.half_width_m, d = bed.grain_diameter_m;
    if (!(h > 0) || !(d > 0) || !(bed.size_spread >= 0 && bed.size_spread < 1) || !(bed.layers > 0))
        throw InputError("deposit_grains: half width, grain diameter and layers must be positive, spread in [0, 1)");
    const double r_max = 0.5 * d * (1 + bed.size_spread), bin = 2 * r_max;
    const int nb = std::max(1, static_cast<int>(std::ceil(2 * h / bin)));
    const auto n = static_cast<std::size_t>(bed.layers * (2 * h / d) * (2 * h / d));
    std::vector<std::vector<std::uint32_t>> bins(static_cast<std::size_t>(nb) * nb);
    std::vector<double> x(n), y(n), z(n), r(n);  // y: elevation of the centre while laying
    std::uint64_t state = 0x9E3779B97F4A7C15ull ^ bed.seed;
    auto uniform = [&state]() {  // splitmix64: the same beds on every platform
        std::uint64_t q = (state += 0x9E3779B97F4A7C15ull);
        q = (q ^ (q >> 30)) * 0xBF58476D1CE4E5B9ull;
        q = (q ^ (q >> 27)) * 0x94D049BB133111EBull;
        return static_cast<double>((q ^ (q >> 31)) >> 11) * 0x1.0p-53;
    };
    auto bin_of = [&](double v) { return std::clamp(static_cast<int>((v + h) / bin), 0, nb - 1); };
    auto rest = [&](double px, double pz, double ri) {  // the centre's elevation where it stops
        double top = ri;  // on the floor
        const int bx = bin_of(px), bz = bin_of(pz);
        for (int a = std::max(0, bx - 1); a <= std::min(nb - 1, bx + 1); ++a)
            for (int b = std::max(0, bz - 1); b <= std::min(nb - 1, bz + 1); ++b)
                for (const std::uint32_t j : bins[static_cast<std::size_t>(a) * nb + b]) {
                    const double rho2 = (px - x[j]) * (px - x[j]) + (pz - z[j]) * (pz - z[j]);
                    const double s = ri + r[j];
                    if (rho2 < s * s) top = std::max(top, y[j] + std::sqrt(s * s - rho2));
                }
        return top;
    };
    for (std::size_t i = 0; i < n; ++i) {
        const double x0 = -h + 2 * h * uniform(), z0 = -h + 2 * h * uniform();
        r[i] = 0.5 * d * (1 + bed.size_spread * (2 * uniform() - 1));
        // The lowest of a few resting places within a diameter of the drop: the grain rolls into a
        // hollow nearby, which keeps the surface about a grain rough (pure ballistic deposition
        // grows columns several grains high).
        double best = std::numeric_limits<double>::infinity();
        for (int t = 0; t < kDepositTries; ++t) {
            const double px = std::clamp(x0 + d * (2 * uniform() - 1), -h, h);
            const double pz = std::clamp(z0 + d * (2 * uniform() - 1), -h, h);
            const double top = rest(px, pz, r[i]);
            if (top < best) best = top, x[i] = px, z[i] = pz;
        }
        y[i] = best;
        bins[static_cast<std::size_t>(bin_of(x[i])) * nb + bin_of(z[i])].push_back(static_cast<std::uint32_t>(i));
    }
    // The bowl, cut below the bed's top: a sphere through its rim circle and its floor.
    const double top = *std::max_element(y.begin(), y.end());
    std::vector<std::size_t> kept;
    const double a = 0.5 * bed.bowl_diameter_m, t = bed.bowl_depth_m;
    const double br = a > 0 && t > 0 ? (a * a + t * t) / (2 * t) : 0.0, bc = top - t + br;
    for (std::size_t i = 0; i < n; ++i)
        if (!(br > 0) || x[i] * x[i] + (y[i] - bc) * (y[i] - bc) + z[i] * z[i] >= br * br) kept.push_back(i);
    GrainField f;
    f.resize(kept.size());
    for (std::size_t k = 0; k < kept.size(); ++k) {
        const std::size_t i = kept[k];
        f.position_m.col(static_cast<Eigen::Index>(k)) = Eigen::Vector3d(x[i], -y[i], z[i]);
        f.radius_m[static_cast<Eigen::Index>(k)] = r[i];
    }
    f.material_names = {"sand"};
    return f;
}

}  // namespace cratersim::morphology
