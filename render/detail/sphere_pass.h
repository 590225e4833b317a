// SPDX-License-Identifier: MIT
// Internal: the OpenGL pass that ray-casts sphere impostors into a float surface buffer.
// views.cpp decides what to draw and how to colour it; sphere_pass.cpp is the only file with GL.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace cratersim::render::detail {

/// A camera: world-to-view and projection matrices (OpenGL conventions, view looks along -z).
struct Camera {
    Eigen::Matrix4f view = Eigen::Matrix4f::Identity();
    Eigen::Matrix4f proj = Eigen::Matrix4f::Identity();
    bool orthographic = true;
};

/// Spheres to draw: centre (world, m) and radius, plus a material tag per sphere
/// (0 = coloured by elevation, 1 = the projectile, drawn in a solid colour).
struct SphereBatch {
    std::vector<float> xyzr;  ///< 4 floats per sphere
    std::vector<std::uint8_t> material;  ///< one per sphere
    std::size_t size() const { return material.size(); }
};

/// Per-pixel result, row 0 at the top. Pixels no sphere covers have hit = 0.
struct SurfaceBuffer {
    int width = 0;
    int height = 0;
    std::vector<float> elevation_m;  ///< -y of the visible surface point
    std::vector<float> shade;  ///< Lambert factor max(n . l, 0) in [0, 1]
    std::vector<float> depth_m;  ///< distance along the view axis (for contact lines)
    std::vector<std::uint8_t> material;
    std::vector<std::uint8_t> hit;
};

/// Largest image side the context accepts (OSMesa's limit).
int max_image_size();

/// Renders the batch. `light_dir_view` points towards the light, in view space.
/// \throws RenderError when no OpenGL 4.5 core context can be created or GL fails.
SurfaceBuffer render_spheres(const SphereBatch& batch, const Camera& camera, int width, int height,
                             const Eigen::Vector3f& light_dir_view);

}  // namespace cratersim::render::detail
