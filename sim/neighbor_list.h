// SPDX-License-Identifier: MIT
// Neighbour search: a cell grid sized for the grains plus Verlet lists with a skin, stored as CSR
// (LAMMPS firstneigh/numneigh). Contact history lives in arrays parallel to the lists and is carried
// over at every rebuild (old pairs sorted and merge-joined with the new ones).
// Large particles (the projectile) are kept out of the grid and get their own short lists, rebuilt
// on their own trigger, so they do not inflate the cell size for everyone.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sim/particles.h"
#include "sim/walls.h"

namespace cratersim::sim {

struct NeighborSettings {
    double skin_m = 0.0;               ///< Verlet skin; lists hold pairs closer than R_i + R_j + skin
    double large_radius_factor = 2.0;  ///< particles above this times the median radius are "large"
    std::size_t parallel_min_particles = 2048;  ///< fewer particles: loops run on one thread
};

/// Counters for reports.
struct NeighborStats {
    std::uint64_t full_rebuilds = 0;   ///< grid + all lists, particles re-sorted by cell
    std::uint64_t large_rebuilds = 0;  ///< large particles' lists only
};

/// All neighbour lists of one particle store. After a full rebuild, particles [0, small_count)
/// are sorted by cell and the large particles follow, in id order.
class NeighborLists {
public:
    /// Classifies particles and sizes the buffers. `history_width`: values per contact. Called again
    /// after particles were added (ids continue, as Particles::append gives them), it keeps the
    /// contact history of the existing lists, matched by particle id, for the next rebuild().
    void init(const Particles& p, const NeighborSettings& settings, std::size_t wall_count, int history_width);

    /// Re-sorts `p` by cell, rebuilds every list and carries the history of surviving contacts
    /// (matched by particle id).
    /// \throws NumericalError for a non-finite position.
    void rebuild(Particles& p, const std::vector<Wall>& walls, int threads);
    /// Rebuilds the large particles' lists only (against the current grid).
    void rebuild_large(const Particles& p);

    /// Largest squared displacement since the last rebuild, for small and large particles, and
    /// whether any position is non-finite (the solver computes it with the drift).
    struct Displacement {
        double small_m2 = 0.0;
        double large_m2 = 0.0;
        bool finite = true;
    };
    /// Positions at the last rebuild (3 x n, column-major; large particles: at their last rebuild).
    const double* reference_positions() const { return reference_position_.data(); }

    std::size_t small_count() const { return small_count_; }
    std::size_t large_count() const { return large_count_; }
    double skin_m() const { return settings_.skin_m; }
    const NeighborStats& stats() const { return stats_; }
    /// Bytes held by the lists, the grid and the history (capacity).
    std::size_t memory_bytes() const;
    /// Current index of the particle with stable id `id`.
    ParticleIndex index_of(std::uint32_t id) const { return index_of_id_[id]; }

    // Small-small pairs (half list, j > i, j ascending): pairs of row i are
    // [pair_offsets[i], pair_offsets[i+1]) of pair_j. Rows of large particles are empty.
    std::vector<std::uint32_t> pair_offsets;
    std::vector<ParticleIndex> pair_j;
    std::vector<double> pair_history;  ///< history_width per pair
    // Reverse index: pairs where particle j is the second body, in ascending pair order.
    std::vector<std::uint32_t> rev_offsets;
    std::vector<std::uint32_t> rev_pair;
    // Large particle l (index small_count + l): [large_offsets[l], large_offsets[l+1]) of large_j.
    std::vector<std::uint32_t> large_offsets;
    std::vector<ParticleIndex> large_j;
    std::vector<double> large_history;
    // Walls near particle i: [wall_offsets[i], wall_offsets[i+1]) of wall_index.
    std::vector<std::uint32_t> wall_offsets;
    std::vector<std::uint8_t> wall_index;
    std::vector<double> wall_history;

    int history_width() const { return width_; }

    /// Every member that a later step or rebuild reads (not the scratch), for checkpoints:
    /// StateWriter or StateReader (sim/state_archive.h).
    template <class Archive>
    void serialize(Archive& a);

private:
    struct Carry {
        std::uint32_t row, col;
        double h[6];
        bool operator<(const Carry& o) const { return row != o.row ? row < o.row : col < o.col; }
    };
    void build_grid_and_sort(Particles& p, int threads);
    void build_pairs(const Particles& p, int threads);
    void build_walls(const Particles& p, const std::vector<Wall>& walls, int threads);
    void build_large(const Particles& p);
    template <class Col, class RowKey, class ColKey>
    void carry_out(std::size_t rows, const std::vector<std::uint32_t>& offsets, const std::vector<Col>& cols,
                   const std::vector<double>& history, RowKey row_key, ColKey col_key, std::vector<Carry>& out) const;
    /// Saves the history of every contact of the current lists, keyed by the ids of the last rebuild.
    void carry_out_all();
    void carry_out_large();
    /// Copies carried history into the CSR list (rows ascending, cols ascending per row).
    void merge(std::vector<Carry>& carry, const std::vector<std::uint32_t>& offsets,
               const std::vector<ParticleIndex>& cols, std::vector<double>& history) const;
    void merge_walls(std::vector<Carry>& carry);

    NeighborSettings settings_;
    NeighborStats stats_;
    int width_ = 3;
    std::size_t n_ = 0, small_count_ = 0, large_count_ = 0, wall_count_ = 0;
    double small_radius_max_ = 0.0;
    std::vector<std::uint8_t> is_large_by_id_;
    std::vector<ParticleIndex> index_of_id_;
    std::vector<std::uint32_t> id_at_rebuild_;  ///< p.id as the lists last saw it (rows are these)
    bool carried_ = false;                      ///< init() has already saved the history
    Eigen::Matrix3Xd reference_position_;
    // Grid over small particles.
    Eigen::Vector3d grid_lo_ = Eigen::Vector3d::Zero();
    double cell_m_ = 0.0;
    int dims_[3] = {1, 1, 1};
    std::vector<std::uint32_t> cell_start_;
    std::vector<std::uint32_t> cell_of_;
    // Scratch, kept between rebuilds so that steady state does not allocate.
    std::vector<ParticleIndex> order_;
    std::vector<std::uint32_t> counts_;
    Particles scratch_;
    std::vector<Carry> carry_pairs_, carry_large_, carry_walls_;
};

}  // namespace cratersim::sim
