// SPDX-License-Identifier: MIT
// Neighbour search: a cell grid sized for the grains plus Verlet lists with a skin, stored as CSR
// (LAMMPS firstneigh/numneigh). Contact history lives in arrays parallel to the lists and is carried
// over at every rebuild (old pairs sorted and merge-joined with the new ones).
// Large particles (the projectile) are kept out of the grid and get their own short lists, rebuilt
// on their own trigger, so they do not inflate the cell size for everyone.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sim/detail/frozen_history.h"
#include "sim/pair_history.h"
#include "sim/particles.h"
#include "sim/walls.h"

namespace cratersim::sim {

struct NeighborSettings {
    double skin_m = 0.0;  ///< Verlet skin; lists hold pairs closer than R_i + R_j + skin
    double large_radius_factor = 2.0;  ///< particles above this times the median radius are "large"
    std::size_t parallel_min_particles = 2048;  ///< fewer particles: loops run on one thread
    /// Sleeping grains (Particles::asleep) stay out of the lists unless an awake body is near: only
    /// the awake grains and the sleepers within the list cutoff plus `halo_m` of one (the halo)
    /// are listed (sim/README.md, "Sleeping grains").
    bool sleeping = false;
    double halo_m = 0.0;  ///< halo width beyond the list cutoff, in m
    double large_halo_m = 0.0;  ///< further reach of a large body's halo (its travel between full rebuilds), in m
    /// The range the solver may move the skin in (set_skin, at a full rebuild); 0: skin_m. The
    /// sleep grid is sized for the largest.
    double skin_min_m = 0.0, skin_max_m = 0.0;
    /// Isolated grains (clearance()): awake grains far from every other body get a bound of their
    /// own instead of the skin's (sim/README.md, "Isolated grains").
    bool isolated_grains = false;
};

/// Counters for reports.
struct NeighborStats {
    std::uint64_t full_rebuilds = 0;  ///< grid + all lists, particles re-sorted by cell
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
    /// The isolated grains (clearance()) are not in small_m2: their largest displacement
    /// (isolated_m) and their least clearance left (isolated_slack_m: clearance minus
    /// displacement, +inf without any) are apart; large_full_m2: the large particles' largest since
    /// the last full rebuild.
    struct Displacement {
        double small_m2 = 0.0;
        double large_m2 = 0.0;
        bool finite = true;
        double isolated_m = 0.0;
        double isolated_slack_m = HUGE_VAL;
        double large_full_m2 = 0.0;
    };
    /// Positions at the last rebuild (3 x n, column-major; large particles: at their last rebuild).
    const double* reference_positions() const { return reference_position_.data(); }

    std::size_t small_count() const { return small_count_; }
    /// Particles [0, active_count) have rows (every small particle when sleeping is off); the
    /// sleeping grains [active_count, small_count) are outside the lists: only halo rows may list
    /// them as second bodies.
    std::size_t active_count() const { return active_count_; }
    /// Grain contacts whose two bodies are both outside the lists (their history is kept by id).
    std::size_t frozen_contact_count() const { return frozen_.size(); }
    /// The next rebuild re-sorts the whole store and re-derives the active block from every
    /// grain's state (after an outside change of Particles::asleep).
    void rescan() { rescan_ = true; }
    std::size_t large_count() const { return large_count_; }
    /// Isolated grains (sim/README.md, "Isolated grains"), per row of the active block: 0, or,
    /// for an awake grain that at the last full rebuild had no listed pair and whose surface lay
    /// farther than 1.5 skins from every other body (grains listed or not, large bodies, walls), a
    /// lower bound on that gap, in m. Such a grain is exempt from the skin's half: no contact is
    /// missed while, for each of them, its displacement plus the largest displacement of any body
    /// stays below its clearance (the solver's rebuild trigger). Empty rows without
    /// NeighborSettings::isolated_grains.
    const std::vector<float>& clearance() const { return clearance_; }
    /// NeighborSettings::isolated_grains from now on (off: no grain is isolated, at once).
    void set_isolated_grains(bool on);
    std::size_t isolated_count() const { return isolated_count_; }
    double skin_m() const { return settings_.skin_m; }
    const NeighborSettings& settings() const { return settings_; }
    /// The skin of the next full rebuild (call it just before rebuild()), within
    /// [skin_min_m, skin_max_m]; the lists and the rebuild trigger use it from that rebuild on.
    void set_skin(double skin_m);
    const NeighborStats& stats() const { return stats_; }
    /// Bytes held by the lists, the grid and the history (capacity).
    std::size_t memory_bytes() const;
    /// Current index of the particle with stable id `id`.
    ParticleIndex index_of(std::uint32_t id) const { return index_of_id_[id]; }

    // Small-small pairs (half list, j > i, j ascending): pairs of row i are
    // [pair_offsets[i], pair_offsets[i+1]) of pair_j. Rows of large particles and of sleepers
    // outside the active block are empty.
    std::vector<std::uint32_t> pair_offsets;
    std::vector<ParticleIndex> pair_j;
    /// history_width per pair, in single precision (PairHistory): the bulk of the step's memory
    /// traffic on a bed at rest (sim/README.md, "Contact history in floats"); the law itself
    /// computes in double. The large particles' and the walls' contacts keep doubles.
    std::vector<PairHistory> pair_history;
    // Reverse index: pairs where particle j is the second body, in ascending pair order (for j in
    // the active block; pairs into sleepers outside it are not indexed).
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

    /// A contact with history keyed by particle ids: grain `row` with grain `col` (pairs; the
    /// history as `row` sees it, antisymmetric under a swap) or with wall `col` (walls).
    struct Carry {
        std::uint32_t row, col;
        double h[6];
        bool operator<(const Carry& o) const { return row != o.row ? row < o.row : col < o.col; }
    };
    /// Appends every small particle's contacts with history to `pairs` and `walls`: the listed ones
    /// and the frozen ones of sleepers (canonical order: listed by row, then frozen by key). The
    /// large particles' contacts are left out.
    void export_history(std::vector<Carry>& pairs, std::vector<Carry>& walls) const;
    /// Contacts handed in by id (a prepared bed's): the next rebuild() takes them as carried
    /// history, as if they had been in the lists (a contact that finds no list entry and is not
    /// between two sleepers outside the lists is dropped, as a carried one is).
    void seed_history(std::vector<Carry> pairs, std::vector<Carry> walls);

    /// Every member that a later step or rebuild reads (not the scratch), for checkpoints:
    /// StateWriter or StateReader (sim/state_archive.h).
    template <class Archive>
    void serialize(Archive& a);

private:
    // Sleeping mode (neighbor_sleep.cpp).
    void rebuild_sleeping(Particles& p, const std::vector<Wall>& walls, int threads);
    void update_sleep_grid(const Particles& p);
    void build_sleep_grid(const Particles& p);
    void sleep_grid_remove(std::uint32_t id);
    bool sleep_grid_insert(std::uint32_t id, const double* x, double r);
    void add_to_block(std::uint32_t cell, int delta);
    std::uint32_t sleep_cell(const double* x) const;
    template <class F>
    void for_sleepers_near(const double* x, double reach, F&& f) const;
    void mark_halo(const Particles& p, int threads);
    void arrange_blocks(Particles& p);
    void build_pairs_sleeping(const Particles& p, int threads);
    void freeze_and_thaw(const Particles& p, std::vector<Carry>& unmatched_pairs, std::vector<Carry>& unmatched_walls);
    void build_grid_and_sort(Particles& p, int threads);
    void build_pairs(const Particles& p, int threads);
    /// Rows [0, rows) of a CSR list in one pass: each thread scans an equal share of the rows into
    /// its own buffer (`buffers`), then the shares are copied into `cols` in row order (the lists a
    /// count pass and a fill pass would give, with half the distance tests). `row(i, out)` appends
    /// row i's columns to `out`. Sets offsets[0..rows] and cols. The same lists for any split.
    /// (Defined in sim/detail/half_list.h, which the two .cpp files of the lists include.)
    template <class Row>
    void fill_rows(std::size_t rows, bool parallel, int threads, std::vector<std::vector<ParticleIndex>>& buffers,
                   std::vector<std::uint32_t>& offsets, std::vector<ParticleIndex>& cols, const Row& row);
    /// The half list's rows [0, rows) by fill_rows: pair_offsets and pair_j.
    template <class Row>
    void fill_half_list(std::size_t rows, bool parallel, int threads, const Row& row)
    {
        fill_rows(rows, parallel, threads, thread_pairs_, pair_offsets, pair_j, row);
    }
    /// Appends row i of the half list: the grains after i in the 27 cells around its cell, closer
    /// than R_i + R_j + skin, ascending (particles are sorted by cell, the cells visited in order).
    /// (Also in sim/detail/half_list.h.)
    void append_half_row(const double* x, const double* rad, std::size_t i, std::vector<ParticleIndex>& out) const;
    /// Calls f(cell) for the cells of the grid within `reach` cells of cell c along each axis, in
    /// cell order (z, then y, then x). (Also in sim/detail/half_list.h.)
    template <class F>
    void for_cells_around(std::uint32_t c, int reach, F&& f) const;
    void build_walls(const Particles& p, const std::vector<Wall>& walls, int threads);
    void build_large(const Particles& p);
    /// clearance() of the rows of the active block, after the lists of a full rebuild.
    void find_isolated(const Particles& p, const std::vector<Wall>& walls);
    /// Appends the contacts with history of rows [r0, r1) to `out`, keyed by ids.
    template <class Col, class H, class RowKey, class ColKey>
    void carry_out(std::size_t r0, std::size_t r1, const std::vector<std::uint32_t>& offsets,
                   const std::vector<Col>& cols, const std::vector<H>& history, RowKey row_key, ColKey col_key,
                   std::vector<Carry>& out) const;
    /// Saves the history of every contact of the current lists, keyed by the ids of the last rebuild.
    void carry_out_all();
    void carry_out_large();
    /// Copies carried history into the CSR list (rows ascending, cols ascending per row).
    /// `unmatched`: when given, receives the carried contacts that found no list entry (ids).
    /// (A carry holds doubles: a PairHistory value goes there and back unchanged.)
    template <class H>
    void merge(std::vector<Carry>& carry, const std::vector<std::uint32_t>& offsets,
               const std::vector<ParticleIndex>& cols, std::vector<H>& history,
               std::vector<Carry>* unmatched = nullptr);
    void merge_walls(std::vector<Carry>& carry, std::vector<Carry>* unmatched = nullptr);

    NeighborSettings settings_;
    NeighborStats stats_;
    int width_ = 3;
    std::size_t n_ = 0, small_count_ = 0, large_count_ = 0, wall_count_ = 0;
    std::size_t active_count_ = 0;
    double small_radius_max_ = 0.0;
    std::vector<std::uint8_t> is_large_by_id_;
    std::vector<ParticleIndex> index_of_id_;
    std::vector<std::uint32_t> id_at_rebuild_;  ///< p.id as the lists last saw it (rows are these)
    bool carried_ = false;  ///< init() has already saved the history
    Eigen::Matrix3Xd reference_position_;
    // Grid over small particles.
    Eigen::Vector3d grid_lo_ = Eigen::Vector3d::Zero();
    double cell_m_ = 0.0;
    int dims_[3] = {1, 1, 1};
    std::vector<std::uint32_t> cell_start_;
    std::vector<std::uint32_t> cell_of_;
    std::vector<float> clearance_;  ///< clearance() (rounded down to float)
    std::size_t isolated_count_ = 0;
    // Scratch, kept between rebuilds so that steady state does not allocate.
    std::vector<ParticleIndex> order_;
    std::vector<std::uint32_t> counts_;
    std::vector<std::vector<ParticleIndex>> thread_pairs_;  ///< fill_half_list's per-thread rows
    Particles scratch_;
    std::vector<Carry> carry_pairs_, carry_large_, carry_walls_;
    std::vector<Carry> carry_sorted_;  ///< merge's counting sort
    mutable std::vector<std::uint32_t> carry_count_;  ///< carry_out's and merge's row offsets
    std::vector<std::uint32_t> carry_next_;
    int threads_ = 1;  ///< of the current rebuild (for the carry-over, which runs before and after)
    // Sleeping mode. The sleep grid holds every sleeping small grain by id (live entries first in
    // each cell's segment, room to spare); sleepers do not move, so it changes only when grains
    // fall asleep or wake (checked at each rebuild).
    detail::FrozenHistory frozen_;
    double sg_cell_m_ = 0.0;
    Eigen::Vector3d sg_lo_ = Eigen::Vector3d::Zero();
    int sg_dims_[3] = {1, 1, 1};
    struct SleepEntry {
        double x[3];
        double r;
        std::uint32_t id;
    };
    std::vector<std::uint32_t> sg_start_, sg_count_;
    std::vector<std::int32_t> sg_block_;  ///< sleepers in the 3 x 3 x 3 cells around each cell
    std::vector<SleepEntry> sg_entries_;  ///< by cell: position, radius and id (sleepers do not move)
    std::vector<std::uint32_t> sg_cell_of_id_;  ///< kNoCell: not in the grid
    bool sg_built_ = false;
    bool rescan_ = true;
    std::vector<std::uint32_t> sort_next_;
    std::vector<std::uint32_t> outside_offsets_;  ///< scratch: halo rows' neighbours outside the block
    std::vector<ParticleIndex> outside_j_;
    std::vector<std::uint8_t> mark_;  ///< by index, scratch: 1 halo, 2 stays/leaves...
    std::vector<ParticleIndex> marked_;  ///< indices with a mark
    std::vector<std::vector<ParticleIndex>> thread_marked_;  ///< mark_halo's and the halo rows' per-thread finds
    std::vector<std::pair<ParticleIndex, ParticleIndex>> moves_;
    std::vector<std::uint8_t> joined_;  ///< by new index: came from outside the active block
    std::vector<Carry> unmatched_pairs_, unmatched_walls_;
};

}  // namespace cratersim::sim
