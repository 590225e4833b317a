// SPDX-License-Identifier: MIT
// Wall constructors (normalise directions, check radii).
#include "sim/walls.h"

#include "core/errors.h"

namespace cratersim::sim {

Wall Wall::plane(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, TypeId type)
{
    if (!(normal.norm() > 0.0)) throw InputError("plane wall needs a non-zero normal");
    return Wall{Shape::Plane, point, normal.normalized(), 0.0, type};
}

Wall Wall::cylinder(const Eigen::Vector3d& point, const Eigen::Vector3d& axis, double radius, TypeId type)
{
    if (!(axis.norm() > 0.0) || !(radius > 0.0)) throw InputError("cylinder wall needs a non-zero axis and radius");
    return Wall{Shape::Cylinder, point, axis.normalized(), radius, type};
}

}  // namespace cratersim::sim
