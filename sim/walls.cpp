// SPDX-License-Identifier: MIT
// Wall constructors (normalise directions, check radii).
#include "sim/walls.h"

#include "core/check.h"
#include "core/errors.h"

namespace cratersim::sim {

Wall Wall::plane(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, TypeId type)
{
    CRATERSIM_CHECK(normal.norm() > 0.0, "plane wall needs a non-zero normal");
    return Wall{Shape::Plane, point, normal.normalized(), 0.0, type};
}

Wall Wall::cylinder(const Eigen::Vector3d& point, const Eigen::Vector3d& axis, double radius, TypeId type)
{
    CRATERSIM_CHECK(axis.norm() > 0.0 && radius > 0.0, "cylinder wall needs a non-zero axis and radius");
    return Wall{Shape::Cylinder, point, axis.normalized(), radius, type};
}

}  // namespace cratersim::sim
