// SPDX-License-Identifier: MIT
// Value-type helpers for grain fields, trajectories and elevation maps.
#include "core/fields.h"

#include <cmath>
#include <cstring>

namespace cratersim {

double metric(const Metrics& m, const std::string& key, double otherwise)
{
    for (const auto& [k, v] : m)
        if (k == key) return v;
    return otherwise;
}

void GrainField::resize(std::size_t n)
{
    const auto cols = static_cast<Eigen::Index>(n);
    position_m.setZero(3, cols);
    velocity_m_s.setZero(3, cols);
    angular_velocity_rad_s.setZero(3, cols);
    radius_m.setZero(cols);
    material_id.assign(n, 0);
}

namespace {
// Bitwise equality, so NaNs compare equal to themselves (round-trip tests).
template <class M>
bool same_bits(const M& a, const M& b)
{
    return a.rows() == b.rows() && a.cols() == b.cols() &&
           (a.size() == 0 || std::memcmp(a.data(), b.data(), sizeof(typename M::Scalar) * a.size()) == 0);
}
}  // namespace

bool GrainField::operator==(const GrainField& o) const
{
    return std::memcmp(&time_s, &o.time_s, sizeof time_s) == 0 && same_bits(position_m, o.position_m) &&
           same_bits(velocity_m_s, o.velocity_m_s) && same_bits(angular_velocity_rad_s, o.angular_velocity_rad_s) &&
           same_bits(radius_m, o.radius_m) && material_id == o.material_id && material_names == o.material_names;
}

std::size_t Trajectory::first_contact(double radius_m) const
{
    for (std::size_t k = 0; k < size(); ++k)
        if (position_m(1, static_cast<Eigen::Index>(k)) + radius_m >= 0.0) return k;
    return size();
}

bool Trajectory::operator==(const Trajectory& o) const
{
    return time_s.size() == o.time_s.size() &&
           (time_s.empty() || std::memcmp(time_s.data(), o.time_s.data(), time_s.size() * sizeof(double)) == 0) &&
           same_bits(position_m, o.position_m) && same_bits(velocity_m_s, o.velocity_m_s) &&
           same_bits(angular_velocity_rad_s, o.angular_velocity_rad_s);
}

bool ElevationMap::operator==(const ElevationMap& o) const
{
    return rows == o.rows && cols == o.cols && cell_size_m == o.cell_size_m && origin_x_m == o.origin_x_m &&
           origin_z_m == o.origin_z_m && reference_level_m == o.reference_level_m &&
           elevation_m.size() == o.elevation_m.size() &&
           (elevation_m.empty() ||
            std::memcmp(elevation_m.data(), o.elevation_m.data(), elevation_m.size() * sizeof(float)) == 0);
}

}  // namespace cratersim
