// SPDX-License-Identifier: MIT
// Static walls: planes (the bed bottom) and cylinders (the container side), each with a contact
// type. A wall is a body of infinite radius and mass (LIGGGHTS `fix wall/gran ... primitive`).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "sim/particles.h"

namespace cratersim::sim {

struct Wall {
    enum class Shape { Plane, Cylinder };
    Shape shape = Shape::Plane;
    Eigen::Vector3d point_m = Eigen::Vector3d::Zero();  ///< a point of the plane, or of the cylinder axis
    Eigen::Vector3d direction =
        Eigen::Vector3d::UnitY();  ///< plane: unit normal towards the particles; cylinder: unit axis
    double radius_m = 0.0;  ///< cylinder inner radius (particles inside)
    TypeId type = 0;

    /// Plane through `point` with unit `normal` pointing to the side where particles live.
    static Wall plane(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, TypeId type);
    /// Cylinder of `radius` around the line through `point` along `axis`; particles inside.
    static Wall cylinder(const Eigen::Vector3d& point, const Eigen::Vector3d& axis, double radius, TypeId type);

    /// Distance from the point `x` to the wall surface (negative: beyond the wall), in m, and the
    /// unit normal `en` from the wall towards x.
    double distance(const double* x, double* en) const
    {
        const double d0 = x[0] - point_m[0], d1 = x[1] - point_m[1], d2 = x[2] - point_m[2];
        const double a = d0 * direction[0] + d1 * direction[1] + d2 * direction[2];
        if (shape == Shape::Plane) {
            en[0] = direction[0];
            en[1] = direction[1];
            en[2] = direction[2];
            return a;
        }
        const double p0 = d0 - a * direction[0], p1 = d1 - a * direction[1], p2 = d2 - a * direction[2];
        const double rho = std::sqrt(p0 * p0 + p1 * p1 + p2 * p2);
        if (rho > 0.0) {
            en[0] = -p0 / rho;
            en[1] = -p1 / rho;
            en[2] = -p2 / rho;
        } else {
            en[0] = en[1] = en[2] = 0.0;
        }
        return radius_m - rho;
    }
};

}  // namespace cratersim::sim
