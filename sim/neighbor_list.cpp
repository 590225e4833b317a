// SPDX-License-Identifier: MIT
// Cell grid, Verlet lists (CSR) and history carry-over. Every loop here is either sequential or
// writes only its own row, so lists come out identical for any thread count.
#include "sim/neighbor_list.h"

#include "sim/detail/cell_grid.h"
#include "sim/detail/half_list.h"
#include "sim/state_archive.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/check.h"
#include "core/errors.h"

namespace cratersim::sim {

namespace {

double dist2(const Eigen::Matrix3Xd& x, std::size_t i, std::size_t j)
{
    const double* a = x.data() + 3 * i;
    const double* b = x.data() + 3 * j;
    const double d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
    return d0 * d0 + d1 * d1 + d2 * d2;
}

template <class H>
bool any_nonzero(const H* h, int w)
{
    for (int k = 0; k < w; ++k)
        if (h[k] != 0.0) return true;
    return false;
}

/// counts[i] holds row sizes (entry i + 1 of offsets); turns them into offsets in place.
void prefix_sum(std::vector<std::uint32_t>& offsets)
{
    offsets[0] = 0;
    for (std::size_t i = 1; i < offsets.size(); ++i) offsets[i] += offsets[i - 1];
}

}  // namespace

void NeighborLists::init(const Particles& p, const NeighborSettings& settings, std::size_t wall_count,
                         int history_width)
{
    CRATERSIM_CHECK(settings.skin_m > 0.0, "neighbour skin must be positive");
    CRATERSIM_CHECK(settings.skin_min_m <= settings.skin_m &&
                        (settings.skin_max_m == 0.0 || settings.skin_m <= settings.skin_max_m),
                    "neighbour skin outside its range");
    CRATERSIM_CHECK(wall_count <= 255, "at most 255 walls");
    // Lists of an earlier init (particles were added since): keep their history for rebuild().
    carry_out_all();
    carried_ = true;
    settings_ = settings;
    width_ = history_width;
    n_ = p.size();
    wall_count_ = wall_count;
    std::vector<double> radii = p.radius_m;
    double median = 0.0;
    if (!radii.empty()) {
        std::nth_element(radii.begin(), radii.begin() + static_cast<std::ptrdiff_t>(radii.size() / 2), radii.end());
        median = radii[radii.size() / 2];
    }
    is_large_by_id_.assign(n_, 0);
    small_count_ = large_count_ = 0;
    small_radius_max_ = 0.0;
    for (std::size_t i = 0; i < n_; ++i) {
        const bool large = p.radius_m[i] > settings.large_radius_factor * median;
        is_large_by_id_[p.id[i]] = large ? 1 : 0;
        if (large) {
            ++large_count_;
        } else {
            ++small_count_;
            small_radius_max_ = std::max(small_radius_max_, p.radius_m[i]);
        }
    }
    active_count_ = small_count_;
    rescan_ = true;
    index_of_id_.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) index_of_id_[p.id[i]] = static_cast<ParticleIndex>(i);
    pair_j.clear();
    pair_history.clear();
    large_j.clear();
    large_history.clear();
    wall_index.clear();
    wall_history.clear();
    pair_offsets.assign(n_ + 1, 0);
    rev_offsets.assign(n_ + 1, 0);
    wall_offsets.assign(n_ + 1, 0);
    large_offsets.assign(large_count_ + 1, 0);
    reference_position_ = p.position_m;
}

void NeighborLists::rebuild(Particles& p, const std::vector<Wall>& walls, int threads)
{
    CRATERSIM_CHECK(p.size() == n_, "particle count changed without re-initialising the neighbour lists");
    threads_ = threads;
    if (settings_.sleeping) {
        rebuild_sleeping(p, walls, threads);
        return;
    }
    if (!carried_) carry_out_all();
    carried_ = false;
    active_count_ = small_count_;
    build_grid_and_sort(p, threads);
    id_at_rebuild_ = p.id;
    build_pairs(p, threads);
    build_walls(p, walls, threads);
    build_large(p);
    find_isolated(p, walls);
    reference_position_ = p.position_m;
    merge(carry_pairs_, pair_offsets, pair_j, pair_history);
    merge(carry_large_, large_offsets, large_j, large_history);
    merge_walls(carry_walls_);
    ++stats_.full_rebuilds;
}

void NeighborLists::rebuild_large(const Particles& p)
{
    carry_out_large();
    build_large(p);
    for (std::size_t i = small_count_; i < n_; ++i)
        reference_position_.col(static_cast<Eigen::Index>(i)) = p.position_m.col(static_cast<Eigen::Index>(i));
    merge(carry_large_, large_offsets, large_j, large_history);
    ++stats_.large_rebuilds;
}

template <class Col, class H, class RowKey, class ColKey>
void NeighborLists::carry_out(std::size_t r0, std::size_t r1, const std::vector<std::uint32_t>& offsets,
                              const std::vector<Col>& cols, const std::vector<H>& history, RowKey row_key,
                              ColKey col_key, std::vector<Carry>& out) const
{
    // Two passes, both parallel over the rows: each row's contacts with history counted, then
    // written at their place, so `out` gets what a serial walk of the rows would append, in order.
    const std::size_t rows = r1 > r0 ? r1 - r0 : 0, base = out.size();
    const bool parallel = n_ >= settings_.parallel_min_particles;
    const auto nr = static_cast<std::int64_t>(rows);
    carry_count_.assign(rows + 1, 0);
#pragma omp parallel for if (parallel) num_threads(threads_) schedule(static)
    for (std::int64_t rr = 0; rr < nr; ++rr) {
        const std::size_t r = r0 + static_cast<std::size_t>(rr);
        std::uint32_t count = 0;
        for (std::uint32_t k = offsets[r]; k < offsets[r + 1]; ++k)
            count += any_nonzero(history.data() + static_cast<std::size_t>(width_) * k, width_) ? 1 : 0;
        carry_count_[static_cast<std::size_t>(rr) + 1] = count;
    }
    for (std::size_t r = 0; r < rows; ++r) carry_count_[r + 1] += carry_count_[r];
    out.resize(base + carry_count_[rows]);
#pragma omp parallel for if (parallel) num_threads(threads_) schedule(static)
    for (std::int64_t rr = 0; rr < nr; ++rr) {
        const std::size_t r = r0 + static_cast<std::size_t>(rr);
        std::size_t q = base + carry_count_[static_cast<std::size_t>(rr)];
        for (std::uint32_t k = offsets[r]; k < offsets[r + 1]; ++k) {
            const H* h = history.data() + static_cast<std::size_t>(width_) * k;
            if (!any_nonzero(h, width_)) continue;
            Carry& c = out[q++];
            c = Carry{row_key(r), col_key(cols[k]), {}};
            std::copy(h, h + width_, c.h);
        }
    }
}

void NeighborLists::carry_out_all()
{
    // Rows: the active block (every small particle without sleeping) and the large particles.
    const bool rebuilt = id_at_rebuild_.size() == n_;  // no rebuild yet: nothing to keep
    const std::size_t active = rebuilt ? active_count_ : 0;
    auto id = [&](std::size_t i) { return id_at_rebuild_[i]; };
    auto wall = [](std::uint8_t w) { return static_cast<std::uint32_t>(w); };
    carry_pairs_.clear();
    carry_walls_.clear();
    carry_out(0, active, pair_offsets, pair_j, pair_history, id, id, carry_pairs_);
    carry_out(0, active, wall_offsets, wall_index, wall_history, id, wall, carry_walls_);
    if (rebuilt) carry_out(small_count_, n_, wall_offsets, wall_index, wall_history, id, wall, carry_walls_);
    carry_out_large();
}

void NeighborLists::export_history(std::vector<Carry>& pairs, std::vector<Carry>& walls) const
{
    if (carried_) {  // init() has taken the lists out already: they are the carries
        for (const Carry& c : carry_pairs_)
            if (c.row < n_ && c.col < n_ && !is_large_by_id_[c.row] && !is_large_by_id_[c.col]) pairs.push_back(c);
        for (const Carry& c : carry_walls_)
            if (c.row < n_ && !is_large_by_id_[c.row]) walls.push_back(c);
    } else if (id_at_rebuild_.size() == n_) {
        auto id = [&](std::size_t i) { return id_at_rebuild_[i]; };
        auto wall = [](std::uint8_t w) { return static_cast<std::uint32_t>(w); };
        carry_out(0, active_count_, pair_offsets, pair_j, pair_history, id, id, pairs);
        carry_out(0, active_count_, wall_offsets, wall_index, wall_history, id, wall, walls);
    }
    for (const detail::FrozenHistory::Entry& e : frozen_.sorted()) {
        Carry c{};
        // FrozenHistory's keys: (lower id, higher id) for a pair, stored with the lower id as the
        // first body; (0xFFFFFF00 | wall, id) for a wall, the high half above any particle id.
        const auto high = static_cast<std::uint32_t>(e.key >> 32), low = static_cast<std::uint32_t>(e.key);
        std::copy(e.h, e.h + width_, c.h);
        const bool wall = (high & 0xFFFFFF00u) == 0xFFFFFF00u;
        c.row = wall ? low : high;
        c.col = wall ? (high & 0xFFu) : low;
        (wall ? walls : pairs).push_back(c);
    }
}

void NeighborLists::seed_history(std::vector<Carry> pairs, std::vector<Carry> walls)
{
    if (!carried_) carry_out_all();
    carried_ = true;
    // Taken over whole where nothing is carried yet (a new solver: a bed's million contacts are
    // not copied once more).
    const auto take = [](std::vector<Carry>& into, std::vector<Carry>& from) {
        if (into.empty()) into.swap(from);
        else into.insert(into.end(), from.begin(), from.end());
    };
    take(carry_pairs_, pairs);
    take(carry_walls_, walls);
}

void NeighborLists::carry_out_large()
{
    const std::size_t rows = id_at_rebuild_.size() == n_ ? large_count_ : 0;
    auto id = [&](std::size_t i) { return id_at_rebuild_[i]; };
    carry_large_.clear();
    carry_out(
        0, rows, large_offsets, large_j, large_history, [&](std::size_t l) { return id(small_count_ + l); }, id,
        carry_large_);
}

void NeighborLists::set_skin(double skin_m)
{
    const double lo = settings_.skin_min_m > 0.0 ? settings_.skin_min_m : settings_.skin_m;
    const double hi = settings_.skin_max_m > 0.0 ? settings_.skin_max_m : settings_.skin_m;
    CRATERSIM_CHECK(skin_m >= lo && skin_m <= hi, "neighbour skin outside its range");
    settings_.skin_m = skin_m;
}

void NeighborLists::build_grid_and_sort(Particles& p, int threads)
{
    const bool parallel = n_ >= settings_.parallel_min_particles;
    const auto n = static_cast<std::int64_t>(n_);
    const double* x = p.position_m.data();
    double lo0 = HUGE_VAL, lo1 = HUGE_VAL, lo2 = HUGE_VAL, hi0 = -HUGE_VAL, hi1 = -HUGE_VAL, hi2 = -HUGE_VAL;
    bool finite = true;
    // clang-format off
#pragma omp parallel for if (parallel) num_threads(threads) schedule(static) reduction(min : lo0, lo1, lo2) reduction(max : hi0, hi1, hi2) reduction(&& : finite)
    // clang-format on
    for (std::int64_t k = 0; k < n; ++k) {
        const auto i = static_cast<std::size_t>(k);
        const double* xi = x + 3 * i;
        if (!(std::isfinite(xi[0]) && std::isfinite(xi[1]) && std::isfinite(xi[2]))) finite = false;
        if (is_large_by_id_[p.id[i]]) continue;
        lo0 = std::min(lo0, xi[0]);
        lo1 = std::min(lo1, xi[1]);
        lo2 = std::min(lo2, xi[2]);
        hi0 = std::max(hi0, xi[0]);
        hi1 = std::max(hi1, xi[1]);
        hi2 = std::max(hi2, xi[2]);
    }
    if (!finite)
        for (std::size_t i = 0; i < n_; ++i)
            if (!p.position_m.col(static_cast<Eigen::Index>(i)).allFinite())
                throw NumericalError("non-finite position of particle " + std::to_string(p.id[i]) +
                                     " at a neighbour-list rebuild");
    Eigen::Vector3d lo(lo0, lo1, lo2), hi(hi0, hi1, hi2);
    if (small_count_ == 0) lo = hi = Eigen::Vector3d::Zero();
    cell_m_ = 2.0 * small_radius_max_ + settings_.skin_m;
    const double max_cells = std::max(64.0, 4.0 * static_cast<double>(small_count_));
    detail::fit_cell_grid(lo, hi, max_cells, cell_m_, dims_);
    grid_lo_ = lo;
    const std::size_t n_cells = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
    cell_start_.assign(n_cells + 1, 0);
    cell_of_.resize(n_);
#pragma omp parallel for if (parallel) num_threads(threads) schedule(static)
    for (std::int64_t k = 0; k < n; ++k) {
        const auto i = static_cast<std::size_t>(k);
        if (is_large_by_id_[p.id[i]]) {
            cell_of_[i] = static_cast<std::uint32_t>(n_cells);  // after every cell
            continue;
        }
        int ix[3];
        for (int d = 0; d < 3; ++d)
            ix[d] = std::clamp(static_cast<int>(std::floor((x[3 * i + static_cast<std::size_t>(d)] - lo[d]) / cell_m_)),
                               0, dims_[d] - 1);
        cell_of_[i] = static_cast<std::uint32_t>(ix[0] + dims_[0] * (ix[1] + dims_[1] * ix[2]));
    }
    for (std::size_t i = 0; i < n_; ++i)
        if (cell_of_[i] != n_cells) ++cell_start_[cell_of_[i] + 1];
    prefix_sum(cell_start_);
    // Counting sort, stable: small by cell, then large in their current (id) order.
    counts_.assign(cell_start_.begin(), cell_start_.end() - 1);
    order_.resize(n_);
    std::size_t next_large = small_count_;
    for (std::size_t i = 0; i < n_; ++i) {
        const std::uint32_t c = cell_of_[i];
        if (c == n_cells) order_[next_large++] = static_cast<ParticleIndex>(i);
        else order_[counts_[c]++] = static_cast<ParticleIndex>(i);
    }
    // Large particles in id order (stable slots for their lists).
    std::sort(order_.begin() + static_cast<std::ptrdiff_t>(small_count_), order_.end(),
              [&](ParticleIndex a, ParticleIndex b) { return p.id[a] < p.id[b]; });
    p.permute(order_, scratch_, parallel ? threads : 1);
    const std::uint32_t* id = p.id.data();
#pragma omp parallel for if (parallel) num_threads(threads) schedule(static)
    for (std::int64_t k = 0; k < n; ++k) index_of_id_[id[k]] = static_cast<ParticleIndex>(k);
    // cell_of_ in the new order.
    const auto cells = static_cast<std::int64_t>(n_cells);
#pragma omp parallel for if (parallel) num_threads(threads) schedule(static)
    for (std::int64_t c = 0; c < cells; ++c)
        for (std::uint32_t i = cell_start_[static_cast<std::size_t>(c)];
             i < cell_start_[static_cast<std::size_t>(c) + 1]; ++i)
            cell_of_[i] = static_cast<std::uint32_t>(c);
}

void NeighborLists::build_pairs(const Particles& p, int threads)
{
    const std::size_t ns = small_count_;
    const double* x = p.position_m.data();
    const double* rad = p.radius_m.data();
    std::fill(pair_offsets.begin(), pair_offsets.end(), 0u);
    fill_half_list(ns, n_ >= settings_.parallel_min_particles, threads,
                   [&](std::size_t i, std::vector<ParticleIndex>& out) { append_half_row(x, rad, i, out); });
    for (std::size_t i = ns + 1; i < pair_offsets.size(); ++i) pair_offsets[i] = pair_offsets[ns];
    // Zeroed in parallel (megabytes at every rebuild); merge() then writes the carried history.
    pair_history.resize(static_cast<std::size_t>(width_) * pair_j.size());
    const auto hist_n = static_cast<std::int64_t>(pair_history.size());
    PairHistory* hist = pair_history.data();
#pragma omp parallel for if (n_ >= settings_.parallel_min_particles) num_threads(threads) schedule(static)
    for (std::int64_t k = 0; k < hist_n; ++k) hist[k] = 0;
    // Reverse index (sequential: ascending pair order within each row).
    std::fill(rev_offsets.begin(), rev_offsets.end(), 0u);
    for (const ParticleIndex j : pair_j) ++rev_offsets[j + 1];
    prefix_sum(rev_offsets);
    rev_pair.resize(pair_j.size());
    counts_.assign(rev_offsets.begin(), rev_offsets.end() - 1);
    for (std::size_t k = 0; k < pair_j.size(); ++k) rev_pair[counts_[pair_j[k]]++] = static_cast<std::uint32_t>(k);
}

void NeighborLists::build_walls(const Particles& p, const std::vector<Wall>& walls, int threads)
{
    // Rows: the active block [0, active_count_) and the large particles [small_count_, n_); the
    // sleepers between have none.
    const std::size_t act = active_count_;
    const auto rows = static_cast<std::int64_t>(act + large_count_);
    const double skin = settings_.skin_m;
    for (int pass = 0; pass < 2; ++pass) {
        // clang-format off
#pragma omp parallel for if (act + large_count_ >= settings_.parallel_min_particles) num_threads(threads) schedule(static)
        // clang-format on
        for (std::int64_t ii = 0; ii < rows; ++ii) {
            const auto i = static_cast<std::int64_t>(static_cast<std::size_t>(ii) < act
                                                         ? static_cast<std::size_t>(ii)
                                                         : small_count_ + (static_cast<std::size_t>(ii) - act));
            const bool large = static_cast<std::size_t>(i) >= small_count_;
            std::uint32_t count = 0;
            std::uint32_t out = pass == 1 ? wall_offsets[static_cast<std::size_t>(i)] : 0;
            for (std::size_t w = 0; w < walls.size(); ++w) {
                double en[3];
                const double d = walls[w].distance(p.position_m.data() + 3 * i, en);
                // Large particles keep every wall: their lists are not rebuilt on their own trigger.
                if (large || d - p.radius_m[static_cast<std::size_t>(i)] < skin) {
                    if (pass == 0) ++count;
                    else wall_index[out++] = static_cast<std::uint8_t>(w);
                }
            }
            if (pass == 0) wall_offsets[static_cast<std::size_t>(i) + 1] = count;
        }
        if (pass == 0) {
            wall_offsets[0] = 0;
            for (std::size_t i = 0; i < act; ++i) wall_offsets[i + 1] += wall_offsets[i];
            std::fill(wall_offsets.begin() + static_cast<std::ptrdiff_t>(act) + 1,
                      wall_offsets.begin() + static_cast<std::ptrdiff_t>(small_count_) + 1, wall_offsets[act]);
            for (std::size_t i = small_count_; i < n_; ++i) wall_offsets[i + 1] += wall_offsets[i];
            wall_index.resize(wall_offsets[n_]);
        }
    }
    wall_history.assign(static_cast<std::size_t>(width_) * wall_index.size(), 0.0);
}

void NeighborLists::build_large(const Particles& p)
{
    // Against small particles: they have moved up to skin/2 since the grid was built, and up to
    // skin since this list's last build; the large particle moves up to skin/2 before its next
    // rebuild. A cutoff of R_B + R_j + 1.5 skin therefore never misses a contact.
    const double skin = settings_.skin_m;
    const double cut_extra = 1.5 * skin;
    large_j.clear();
    large_offsets.assign(large_count_ + 1, 0);
    for (std::size_t l = 0; l < large_count_; ++l) {
        const std::size_t b = small_count_ + l;
        const auto bc = static_cast<Eigen::Index>(b);
        const double rb = p.radius_m[b];
        if (small_count_ > 0) {
            const double reach = rb + small_radius_max_ + cut_extra + 0.5 * skin;
            int lo_i[3], hi_i[3];
            bool empty = false;
            for (int d = 0; d < 3; ++d) {
                const double xb = p.position_m(d, bc);
                lo_i[d] = static_cast<int>(
                    std::floor(std::clamp((xb - reach - grid_lo_[d]) / cell_m_, -1.0, dims_[d] + 1.0)));
                hi_i[d] = static_cast<int>(
                    std::floor(std::clamp((xb + reach - grid_lo_[d]) / cell_m_, -1.0, dims_[d] + 1.0)));
                // Edge cells hold every particle clamped into them.
                lo_i[d] = std::clamp(lo_i[d], 0, dims_[d] - 1);
                hi_i[d] = std::clamp(hi_i[d], 0, dims_[d] - 1);
                if (lo_i[d] > hi_i[d]) empty = true;
            }
            if (!empty)
                for (int z = lo_i[2]; z <= hi_i[2]; ++z)
                    for (int y = lo_i[1]; y <= hi_i[1]; ++y)
                        for (int xx = lo_i[0]; xx <= hi_i[0]; ++xx) {
                            const std::size_t cc = static_cast<std::size_t>(xx + dims_[0] * (y + dims_[1] * z));
                            for (std::uint32_t j = cell_start_[cc]; j < cell_start_[cc + 1]; ++j) {
                                const double cut = rb + p.radius_m[j] + cut_extra;
                                if (dist2(p.position_m, b, j) < cut * cut) large_j.push_back(j);
                            }
                        }
        }
        // Other large particles with a higher slot (few: brute force among them only).
        for (std::size_t m = l + 1; m < large_count_; ++m) {
            const std::size_t c = small_count_ + m;
            const double cut = rb + p.radius_m[c] + 2.0 * skin;
            if (dist2(p.position_m, b, c) < cut * cut) large_j.push_back(static_cast<ParticleIndex>(c));
        }
        large_offsets[l + 1] = static_cast<std::uint32_t>(large_j.size());
    }
    large_history.assign(static_cast<std::size_t>(width_) * large_j.size(), 0.0);
}

void NeighborLists::set_isolated_grains(bool on)
{
    settings_.isolated_grains = on;
    if (on) return;
    std::fill(clearance_.begin(), clearance_.end(), 0.0f);
    isolated_count_ = 0;
}

void NeighborLists::find_isolated(const Particles& p, const std::vector<Wall>& walls)
{
    clearance_.assign(active_count_, 0.0f);
    isolated_count_ = 0;
    if (!settings_.isolated_grains) return;
    const double skin = settings_.skin_m;
    const double least = 1.5 * skin;
    const double* x = p.position_m.data();
    const double* rad = p.radius_m.data();
    // A grain lies in its cell's box (the grid spans the block's positions at this rebuild), so a
    // grid particle outside the 5 x 5 x 5 cells around it has its centre at least 2 cells away.
    const double beyond_block = 2.0 * cell_m_ - small_radius_max_;
    // With sleeping, the sleepers outside the active block are farther than the list cutoff plus
    // the halo from every awake grain (mark_halo): a gap above skin + halo.
    const double outside = settings_.sleeping ? skin + settings_.halo_m : HUGE_VAL;
    const auto rows = static_cast<std::int64_t>(active_count_);
    std::size_t count = 0;
    // clang-format off
#pragma omp parallel for if (active_count_ >= settings_.parallel_min_particles) num_threads(threads_) schedule(static) reduction(+ : count)
    // clang-format on
    for (std::int64_t ii = 0; ii < rows; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        if (p.asleep[i] || pair_offsets[i + 1] != pair_offsets[i] || rev_offsets[i + 1] != rev_offsets[i]) continue;
        const double* xi = x + 3 * i;
        const double ri = rad[i];
        double g = std::min(beyond_block - ri, outside);
        for (const Wall& wall : walls) {
            double en[3];
            g = std::min(g, wall.distance(xi, en) - ri);
        }
        for (std::size_t b = small_count_; b < n_; ++b) {
            const double d0 = xi[0] - x[3 * b], d1 = xi[1] - x[3 * b + 1], d2 = xi[2] - x[3 * b + 2];
            g = std::min(g, std::sqrt(d0 * d0 + d1 * d1 + d2 * d2) - ri - rad[b]);
        }
        if (!(g > least)) continue;
        for_cells_around(cell_of_[i], 2, [&](std::size_t cc) {
            for (std::uint32_t j = cell_start_[cc]; j < cell_start_[cc + 1]; ++j) {
                if (j == i) continue;
                const double d0 = xi[0] - x[3 * j], d1 = xi[1] - x[3 * j + 1], d2 = xi[2] - x[3 * j + 2];
                g = std::min(g, std::sqrt(d0 * d0 + d1 * d1 + d2 * d2) - ri - rad[j]);
            }
        });
        if (!(g > least)) continue;
        float gf = static_cast<float>(g);
        if (static_cast<double>(gf) > g) gf = std::nextafter(gf, 0.0f);  // a lower bound
        clearance_[i] = gf;
        ++count;
    }
    isolated_count_ = count;
}

template <class H>
void NeighborLists::merge(std::vector<Carry>& carry, const std::vector<std::uint32_t>& offsets,
                          const std::vector<ParticleIndex>& cols, std::vector<H>& history,
                          std::vector<Carry>* unmatched)
{
    const bool pairs = &offsets == &pair_offsets;
    const std::size_t rows = offsets.size() - 1;
    const auto gone = static_cast<std::uint32_t>(rows);  // a row past the last: dropped below
    const bool parallel = n_ >= settings_.parallel_min_particles;
    const auto m = static_cast<std::int64_t>(carry.size());
#pragma omp parallel for if (parallel) num_threads(threads_) schedule(static)
    for (std::int64_t qq = 0; qq < m; ++qq) {
        Carry& c = carry[static_cast<std::size_t>(qq)];
        if (c.row >= n_ || c.col >= n_) {  // an id no longer present
            c.row = gone;
            continue;
        }
        if (pairs) {  // ids -> current indices, normalised to row < col (history is antisymmetric)
            std::uint32_t a = index_of_id_[c.row], b = index_of_id_[c.col];
            if (a > b) {
                std::swap(a, b);
                for (int k = 0; k < width_; ++k) c.h[k] = -c.h[k];
            }
            c.row = a;
            c.col = b;
        } else {  // large: row id -> slot (a particle no longer large has no slot)
            const std::uint32_t b = index_of_id_[c.row];
            c.row = b >= small_count_ ? static_cast<std::uint32_t>(b - small_count_) : gone;
            c.col = index_of_id_[c.col];
        }
    }
    // Sorted by row (rows no longer present last, as `gone`), then by column: a counting sort by
    // row and each row's few carries by column (insertion sort). The keys are unique, so this is
    // the order std::sort gave, in linear time.
    carry_count_.assign(rows + 2, 0);
    for (const Carry& c : carry) ++carry_count_[c.row + 1];
    for (std::size_t r = 0; r <= rows; ++r) carry_count_[r + 1] += carry_count_[r];
    carry_next_.assign(carry_count_.begin(), carry_count_.end() - 1);
    carry_sorted_.resize(carry.size());
    for (const Carry& c : carry) carry_sorted_[carry_next_[c.row]++] = c;
    carry.swap(carry_sorted_);
    const auto nr = static_cast<std::int64_t>(rows);
#pragma omp parallel for if (parallel) num_threads(threads_) schedule(static)
    for (std::int64_t rr = 0; rr < nr; ++rr) {
        const auto r = static_cast<std::size_t>(rr);
        for (std::uint32_t q = carry_count_[r] + 1; q < carry_count_[r + 1]; ++q)
            for (std::uint32_t p = q; p > carry_count_[r] && carry[p].col < carry[p - 1].col; --p)
                std::swap(carry[p], carry[p - 1]);
    }
    // Each row's carries walked against its list, which is sorted by column: rows in parallel,
    // unless the unmatched ones are wanted (in row order).
    const auto walk = [&](std::size_t r, std::vector<Carry>* missed) {
        std::uint32_t k = offsets[r];
        const std::uint32_t end = offsets[r + 1];
        for (std::uint32_t q = carry_count_[r]; q < carry_count_[r + 1]; ++q) {
            while (k < end && cols[k] < carry[q].col) ++k;
            if (k < end && cols[k] == carry[q].col) {
                H* h = history.data() + static_cast<std::size_t>(width_) * k;
                for (int c = 0; c < width_; ++c) h[c] = static_cast<H>(carry[q].h[c]);
            } else if (missed) missed->push_back(carry[q]);
        }
    };
    if (unmatched) {
        for (std::size_t r = 0; r < rows; ++r) walk(r, unmatched);
        return;
    }
#pragma omp parallel for if (parallel) num_threads(threads_) schedule(static)
    for (std::int64_t rr = 0; rr < nr; ++rr) walk(static_cast<std::size_t>(rr), nullptr);
}

template void NeighborLists::merge(std::vector<Carry>&, const std::vector<std::uint32_t>&,
                                   const std::vector<ParticleIndex>&, std::vector<PairHistory>&, std::vector<Carry>*);
template void NeighborLists::merge(std::vector<Carry>&, const std::vector<std::uint32_t>&,
                                   const std::vector<ParticleIndex>&, std::vector<double>&, std::vector<Carry>*);

void NeighborLists::merge_walls(std::vector<Carry>& carry, std::vector<Carry>* unmatched)
{
    for (Carry& c : carry) c.row = c.row < n_ ? index_of_id_[c.row] : static_cast<std::uint32_t>(n_);
    std::sort(carry.begin(), carry.end());
    // Carries are sorted by row: walk them, each against its row's wall list.
    for (std::size_t q = 0; q < carry.size(); ++q) {
        const std::uint32_t r = carry[q].row;
        if (r >= n_) continue;
        bool found = false;
        for (std::uint32_t k = wall_offsets[r]; k < wall_offsets[r + 1]; ++k)
            if (wall_index[k] == carry[q].col) {
                std::copy(carry[q].h, carry[q].h + width_, wall_history.data() + static_cast<std::size_t>(width_) * k);
                found = true;
                break;
            }
        if (!found && unmatched) unmatched->push_back(carry[q]);
    }
}

std::size_t NeighborLists::memory_bytes() const
{
    auto bytes = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
    return bytes(pair_offsets) + bytes(pair_j) + bytes(pair_history) + bytes(rev_offsets) + bytes(rev_pair) +
           bytes(large_offsets) + bytes(large_j) + bytes(large_history) + bytes(wall_offsets) + bytes(wall_index) +
           bytes(wall_history) + bytes(is_large_by_id_) + bytes(index_of_id_) + bytes(id_at_rebuild_) +
           bytes(cell_start_) + bytes(cell_of_) + bytes(clearance_) + bytes(order_) + bytes(counts_) +
           bytes(carry_pairs_) + bytes(carry_large_) + bytes(carry_walls_) + bytes(carry_sorted_) +
           bytes(carry_count_) + bytes(carry_next_) + frozen_.memory_bytes() + bytes(sg_start_) + bytes(sg_count_) +
           bytes(sg_block_) + bytes(sg_entries_) + bytes(sg_cell_of_id_) + bytes(mark_) + bytes(marked_) +
           bytes(moves_) + bytes(joined_) + bytes(sort_next_) + bytes(outside_offsets_) + bytes(outside_j_) +
           static_cast<std::size_t>(reference_position_.size()) * sizeof(double);
}

}  // namespace cratersim::sim

namespace cratersim::sim {

template <class Archive>
void NeighborLists::serialize(Archive& a)
{
    a.tag(0x4C495354u);  // "LIST"
    a.value(settings_);
    a.value(stats_);
    a.value(width_);
    a.value(n_);
    a.value(small_count_);
    a.value(large_count_);
    a.value(wall_count_);
    a.value(small_radius_max_);
    a.vector(is_large_by_id_);
    a.vector(index_of_id_);
    a.vector(id_at_rebuild_);
    a.value(carried_);
    a.matrix(reference_position_);
    double lo[3] = {grid_lo_[0], grid_lo_[1], grid_lo_[2]};
    a.value(lo);
    grid_lo_ = Eigen::Vector3d(lo[0], lo[1], lo[2]);
    a.value(cell_m_);
    a.value(dims_);
    a.vector(cell_start_);
    a.vector(cell_of_);
    a.vector(clearance_);
    a.value(isolated_count_);
    a.vector(carry_pairs_);
    a.vector(carry_large_);
    a.vector(carry_walls_);
    a.vector(pair_offsets);
    a.vector(pair_j);
    a.vector(pair_history);
    a.vector(rev_offsets);
    a.vector(rev_pair);
    a.vector(large_offsets);
    a.vector(large_j);
    a.vector(large_history);
    a.vector(wall_offsets);
    a.vector(wall_index);
    a.vector(wall_history);
    a.value(active_count_);
    a.value(rescan_);
    std::vector<detail::FrozenHistory::Entry> frozen;
    if constexpr (!Archive::kReading) frozen = frozen_.sorted();
    a.vector(frozen);
    if constexpr (Archive::kReading) {
        frozen_.clear();
        for (const auto& e : frozen) frozen_.insert(e);
        sg_built_ = false;  // rebuilt from the particles at the next rebuild (its contents are a set)
    }
}

template void NeighborLists::serialize<StateWriter>(StateWriter&);
template void NeighborLists::serialize<StateReader>(StateReader&);

}  // namespace cratersim::sim
