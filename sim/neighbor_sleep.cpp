// SPDX-License-Identifier: MIT
// Neighbour lists with sleeping grains (sim/README.md, "Sleeping grains"). The store is kept as
// [active block | sleepers outside the lists | large particles]: the active block holds the awake
// grains and the sleepers within the list cutoff plus the halo width of an awake body, sorted by
// cell; only it has rows. Sleepers never move, so the block outside the lists changes only at the
// grains that cross the boundary, and a rebuild costs O(active grains + crossings), not O(bed).
// A sleep grid (cells of sleeping grains, by id) finds the sleepers near awake bodies. Contacts
// between two grains outside the lists keep their history by id in a FrozenHistory table.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

#include <omp.h>

#include "core/errors.h"
#include "sim/detail/cell_grid.h"
#include "sim/detail/half_list.h"
#include "sim/neighbor_list.h"

namespace cratersim::sim {

namespace {

constexpr std::uint32_t kNoCell = std::numeric_limits<std::uint32_t>::max();

/// Room for sleepers that arrive later in a cell of the sleep grid.
std::uint32_t cell_capacity(std::uint32_t count) { return count + 4 + count / 4; }

}  // namespace

std::uint32_t NeighborLists::sleep_cell(const double* x) const
{
    int ix[3];
    for (int d = 0; d < 3; ++d)
        ix[d] = std::clamp(static_cast<int>(std::floor((x[d] - sg_lo_[d]) / sg_cell_m_)), 0, sg_dims_[d] - 1);
    return static_cast<std::uint32_t>(ix[0] + sg_dims_[0] * (ix[1] + sg_dims_[1] * ix[2]));
}

void NeighborLists::build_sleep_grid(const Particles& p)
{
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(HUGE_VAL), hi = Eigen::Vector3d::Constant(-HUGE_VAL);
    for (std::size_t i = 0; i < small_count_; ++i) {
        const auto c = static_cast<Eigen::Index>(i);
        lo = lo.cwiseMin(p.position_m.col(c));
        hi = hi.cwiseMax(p.position_m.col(c));
    }
    if (small_count_ == 0) lo = hi = Eigen::Vector3d::Zero();
    // As wide as the farthest query of a small grain (the halo's) at the largest skin: every query
    // then spans at most the 3 x 3 x 3 cells around its point.
    sg_cell_m_ = 2.0 * small_radius_max_ + std::max(settings_.skin_m, settings_.skin_max_m) + settings_.halo_m;
    const double max_cells = std::max(64.0, 2.0 * static_cast<double>(small_count_));
    detail::fit_cell_grid(lo, hi, max_cells, sg_cell_m_, sg_dims_);
    sg_lo_ = lo;
    const std::size_t cells = static_cast<std::size_t>(sg_dims_[0]) * sg_dims_[1] * sg_dims_[2];
    sg_count_.assign(cells, 0);
    sg_cell_of_id_.assign(n_, kNoCell);
    for (std::size_t i = 0; i < small_count_; ++i)
        if (p.asleep[i]) ++sg_count_[sleep_cell(p.position_m.data() + 3 * i)];
    sg_start_.resize(cells + 1);
    sg_start_[0] = 0;
    for (std::size_t c = 0; c < cells; ++c) sg_start_[c + 1] = sg_start_[c] + cell_capacity(sg_count_[c]);
    sg_entries_.resize(sg_start_[cells]);
    std::fill(sg_count_.begin(), sg_count_.end(), 0u);
    sg_block_.assign(cells, 0);
    // In index order, so that the grid's contents are the same for the same store.
    for (std::size_t i = 0; i < small_count_; ++i) {
        if (!p.asleep[i]) continue;
        const double* x = p.position_m.data() + 3 * i;
        const std::uint32_t c = sleep_cell(x);
        sg_entries_[sg_start_[c] + sg_count_[c]++] = SleepEntry{{x[0], x[1], x[2]}, p.radius_m[i], p.id[i]};
        sg_cell_of_id_[p.id[i]] = c;
    }
    for (std::size_t c = 0; c < cells; ++c)
        if (sg_count_[c] > 0) add_to_block(static_cast<std::uint32_t>(c), static_cast<int>(sg_count_[c]));
    sg_built_ = true;
}

void NeighborLists::add_to_block(std::uint32_t c, int delta)
{
    // sg_block_[c]: sleepers in the 3 x 3 x 3 cells around c, so that a query around a point whose
    // cell's block is empty costs one load (the awake grains inside an awake region).
    const int cx = static_cast<int>(c % static_cast<std::uint32_t>(sg_dims_[0]));
    const int cy =
        static_cast<int>((c / static_cast<std::uint32_t>(sg_dims_[0])) % static_cast<std::uint32_t>(sg_dims_[1]));
    const int cz = static_cast<int>(c / static_cast<std::uint32_t>(sg_dims_[0] * sg_dims_[1]));
    for (int z = std::max(cz - 1, 0); z <= std::min(cz + 1, sg_dims_[2] - 1); ++z)
        for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, sg_dims_[1] - 1); ++y)
            for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, sg_dims_[0] - 1); ++x)
                sg_block_[static_cast<std::size_t>(x + sg_dims_[0] * (y + sg_dims_[1] * z))] += delta;
}

void NeighborLists::sleep_grid_remove(std::uint32_t id)
{
    const std::uint32_t c = sg_cell_of_id_[id];
    SleepEntry* seg = sg_entries_.data() + sg_start_[c];
    const std::uint32_t n = sg_count_[c];
    for (std::uint32_t k = 0; k < n; ++k)
        if (seg[k].id == id) {
            seg[k] = seg[n - 1];
            --sg_count_[c];
            add_to_block(c, -1);
            break;
        }
    sg_cell_of_id_[id] = kNoCell;
}

bool NeighborLists::sleep_grid_insert(std::uint32_t id, const double* x, double r)
{
    const std::uint32_t c = sleep_cell(x);
    if (sg_start_[c] + sg_count_[c] >= sg_start_[c + 1]) return false;  // the cell is full: rebuild
    sg_entries_[sg_start_[c] + sg_count_[c]++] = SleepEntry{{x[0], x[1], x[2]}, r, id};
    sg_cell_of_id_[id] = c;
    add_to_block(c, 1);
    return true;
}

void NeighborLists::update_sleep_grid(const Particles& p)
{
    if (!sg_built_ || sg_cell_of_id_.size() != n_) {
        build_sleep_grid(p);
        return;
    }
    // Grains change state only inside the active block (the solver wakes and puts to sleep only
    // listed grains; a full rescan after init() or a load rebuilds the grid instead).
    bool overflow = false;
    for (std::size_t i = 0; i < active_count_; ++i) {
        const std::uint32_t id = p.id[i];
        const bool in = sg_cell_of_id_[id] != kNoCell;
        if (p.asleep[i] && !in) {
            if (!sleep_grid_insert(id, p.position_m.data() + 3 * i, p.radius_m[i])) overflow = true;
        } else if (!p.asleep[i] && in) {
            sleep_grid_remove(id);
        }
    }
    if (overflow) build_sleep_grid(p);
}

template <class F>
void NeighborLists::for_sleepers_near(const double* x, double reach, F&& f) const
{
    // Within one cell of x's cell (every query's reach is below a cell): nothing there, nothing to do.
    if (reach <= sg_cell_m_ && sg_block_[sleep_cell(x)] == 0) return;
    int lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
        lo[d] =
            static_cast<int>(std::floor(std::clamp((x[d] - reach - sg_lo_[d]) / sg_cell_m_, -1.0, sg_dims_[d] + 1.0)));
        hi[d] =
            static_cast<int>(std::floor(std::clamp((x[d] + reach - sg_lo_[d]) / sg_cell_m_, -1.0, sg_dims_[d] + 1.0)));
        lo[d] = std::clamp(lo[d], 0, sg_dims_[d] - 1);  // edge cells hold every grain clamped into them
        hi[d] = std::clamp(hi[d], 0, sg_dims_[d] - 1);
    }
    // Cells whose box lies beyond `reach` of x are skipped (edge cells, which hold the grains
    // clamped into them, are never skipped on their outer side).
    const double reach2 = reach * reach;
    auto gap = [&](int d, int i) {
        const double a = sg_lo_[d] + i * sg_cell_m_, b = a + sg_cell_m_;
        if (x[d] < a && i > 0) return a - x[d];
        if (x[d] > b && i < sg_dims_[d] - 1) return x[d] - b;
        return 0.0;
    };
    for (int z = lo[2]; z <= hi[2]; ++z) {
        const double gz = gap(2, z);
        for (int y = lo[1]; y <= hi[1]; ++y) {
            const double gy = gap(1, y);
            for (int xx = lo[0]; xx <= hi[0]; ++xx) {
                const double gx = gap(0, xx);
                if (gx * gx + gy * gy + gz * gz > reach2) continue;
                const std::size_t c = static_cast<std::size_t>(xx + sg_dims_[0] * (y + sg_dims_[1] * z));
                const SleepEntry* seg = sg_entries_.data() + sg_start_[c];
                for (std::uint32_t k = 0; k < sg_count_[c]; ++k) f(seg[k]);
            }
        }
    }
}

void NeighborLists::mark_halo(const Particles& p, int threads)
{
    // The new active block: every awake grain, and every sleeper within the list cutoff plus the
    // halo width of an awake grain (plus the large bodies' extra reach of theirs). A superset of
    // the sleepers that an awake body can touch before the next full rebuild. The awake grains
    // are shared among the threads; a grain is claimed by the first thread to mark it (an atomic
    // byte), so each is found once; the union is sorted, the same set for any split.
    if (mark_.size() != small_count_) mark_.assign(small_count_, 0);
    marked_.clear();
    const double* x = p.position_m.data();
    const double* rad = p.radius_m.data();
    const auto halo_of = [&](std::size_t i, double extra, auto&& mark) {
        const double* xi = x + 3 * i;
        for_sleepers_near(xi, rad[i] + small_radius_max_ + extra, [&](const SleepEntry& e) {
            const double d0 = xi[0] - e.x[0], d1 = xi[1] - e.x[1], d2 = xi[2] - e.x[2];
            const double cut = rad[i] + e.r + extra;
            if (d0 * d0 + d1 * d1 + d2 * d2 < cut * cut) mark(index_of_id_[e.id]);
        });
    };
    const double extra = settings_.skin_m + settings_.halo_m;
    const bool parallel = active_count_ >= settings_.parallel_min_particles;
    const int requested = parallel ? std::max(threads, 1) : 1;
    if (thread_marked_.size() < static_cast<std::size_t>(requested))
        thread_marked_.resize(static_cast<std::size_t>(requested));
    int team = 1;
    const auto rows = static_cast<std::int64_t>(active_count_);
#pragma omp parallel if (parallel) num_threads(requested)
    {
        const auto t = static_cast<std::size_t>(omp_get_thread_num());
#pragma omp single nowait
        team = omp_get_num_threads();
        std::vector<ParticleIndex>& out = thread_marked_[t];
        out.clear();
        const auto claim = [&](std::size_t j) {
            std::atomic_ref<std::uint8_t> m(mark_[j]);
            if (m.load(std::memory_order_relaxed) == 0 && m.exchange(1, std::memory_order_relaxed) == 0)
                out.push_back(static_cast<ParticleIndex>(j));
        };
#pragma omp for schedule(static)
        for (std::int64_t ii = 0; ii < rows; ++ii) {
            const auto i = static_cast<std::size_t>(ii);
            if (p.asleep[i]) continue;
            claim(i);
            halo_of(i, extra, claim);
        }
    }
    for (std::size_t t = 0; t < static_cast<std::size_t>(team); ++t)
        marked_.insert(marked_.end(), thread_marked_[t].begin(), thread_marked_[t].end());
    const auto mark = [&](std::size_t j) {
        if (!mark_[j]) {
            mark_[j] = 1;
            marked_.push_back(static_cast<ParticleIndex>(j));
        }
    };
    const double large_extra = 1.5 * settings_.skin_m + settings_.halo_m + settings_.large_halo_m;
    for (std::size_t b = small_count_; b < n_; ++b) halo_of(b, large_extra, mark);
    // Canonical order (the sleep grid's internal order and the threads' split do not show).
    std::sort(marked_.begin(), marked_.end());
}

void NeighborLists::arrange_blocks(Particles& p)
{
    const std::size_t A = active_count_;  // old active block [0, A)
    const std::size_t ns = small_count_;
    const std::size_t B = marked_.size();  // new active block [0, B)
    // Cell grid over the new active block.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(HUGE_VAL), hi = Eigen::Vector3d::Constant(-HUGE_VAL);
    for (const ParticleIndex i : marked_) {
        lo = lo.cwiseMin(p.position_m.col(i));
        hi = hi.cwiseMax(p.position_m.col(i));
    }
    if (B == 0) lo = hi = Eigen::Vector3d::Zero();
    cell_m_ = 2.0 * small_radius_max_ + settings_.skin_m;
    const double max_cells = std::max(64.0, 4.0 * static_cast<double>(B));
    detail::fit_cell_grid(lo, hi, max_cells, cell_m_, dims_);
    grid_lo_ = lo;
    const std::size_t n_cells = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
    cell_start_.assign(n_cells + 1, 0);
    counts_.resize(B);  // cell of marked_[k]
    for (std::size_t k = 0; k < B; ++k) {
        const ParticleIndex i = marked_[k];
        int ix[3];
        for (int d = 0; d < 3; ++d)
            ix[d] = std::clamp(static_cast<int>(std::floor((p.position_m(d, i) - lo[d]) / cell_m_)), 0, dims_[d] - 1);
        const auto c = static_cast<std::uint32_t>(ix[0] + dims_[0] * (ix[1] + dims_[1] * ix[2]));
        counts_[k] = c;
        ++cell_start_[c + 1];
    }
    for (std::size_t c = 0; c < n_cells; ++c) cell_start_[c + 1] += cell_start_[c];
    // Counting sort, stable (marked_ is in index order): the new active block's sources.
    order_.resize(B);
    sort_next_.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t k = 0; k < B; ++k) order_[sort_next_[counts_[k]]++] = marked_[k];
    // The block outside the lists, [B, ns): stayers keep their slots; the holes (slots whose
    // grain joins the active block) take the leavers (sleepers no longer near an awake body) and
    // the stayers displaced by a grown active block, in ascending order.
    moves_.clear();
    std::vector<std::pair<ParticleIndex, ParticleIndex>>& m = moves_;
    // Holes, ascending, into m[].first; fillers, ascending, into m[].second.
    std::size_t holes = 0;
    for (std::size_t s = B; s < std::min(A, ns); ++s)
        if (mark_[s]) m.push_back({static_cast<ParticleIndex>(s), 0}), ++holes;
    for (const ParticleIndex j : marked_)
        if (j >= std::max(A, B)) m.push_back({j, 0}), ++holes;
    std::size_t f = 0;
    auto filler = [&](std::size_t s) {
        if (f >= m.size()) throw NumericalError("neighbour lists: sleeping blocks do not add up (internal)");
        m[f++].second = static_cast<ParticleIndex>(s);
    };
    for (std::size_t s = 0; s < std::min(A, B); ++s)
        if (!mark_[s]) filler(s);  // a leaver inside the new active range
    for (std::size_t s = A; s < B; ++s)
        if (!mark_[s]) filler(s);  // a stayer displaced by the grown active block
    if (f != holes) throw NumericalError("neighbour lists: sleeping blocks do not add up (internal)");
    // Joiners, by new index: they may have contacts in the frozen table.
    joined_.assign(B, 0);
    for (std::size_t k = 0; k < B; ++k) joined_[k] = order_[k] >= A && order_[k] < ns ? 1 : 0;
    for (const ParticleIndex j : marked_) mark_[j] = 0;
    p.rearrange(order_, moves_, scratch_);
    if (id_at_rebuild_.size() != n_) id_at_rebuild_ = p.id;
    for (std::size_t k = 0; k < B; ++k) {
        index_of_id_[p.id[k]] = static_cast<ParticleIndex>(k);
        id_at_rebuild_[k] = p.id[k];
    }
    for (const auto& [dst, src] : moves_) {
        index_of_id_[p.id[dst]] = dst;
        id_at_rebuild_[dst] = p.id[dst];
    }
    // cell_of_ over the new active block.
    cell_of_.resize(n_);
    for (std::size_t c = 0; c < n_cells; ++c)
        for (std::uint32_t i = cell_start_[c]; i < cell_start_[c + 1]; ++i) cell_of_[i] = static_cast<std::uint32_t>(c);
    active_count_ = B;
}

void NeighborLists::build_pairs_sleeping(const Particles& p, int threads)
{
    const std::size_t B = active_count_;
    const double skin = settings_.skin_m;
    const double* x = p.position_m.data();
    const double* rad = p.radius_m.data();
    for (std::size_t i = 0; i <= B; ++i) pair_offsets[i] = 0;
    // The halo's neighbours outside the active block, by row, ascending (all after the block).
    outside_offsets_.resize(B + 1);
    fill_rows(B, B >= settings_.parallel_min_particles, threads, thread_marked_, outside_offsets_, outside_j_,
              [&](std::size_t i, std::vector<ParticleIndex>& out) {
                  if (!p.asleep[i]) return;
                  const double* xi = x + 3 * i;
                  const std::size_t tail = out.size();
                  for_sleepers_near(xi, rad[i] + small_radius_max_ + skin, [&](const SleepEntry& e) {
                      const double d0 = xi[0] - e.x[0], d1 = xi[1] - e.x[1], d2 = xi[2] - e.x[2];
                      const double cut = rad[i] + e.r + skin;
                      if (!(d0 * d0 + d1 * d1 + d2 * d2 < cut * cut)) return;
                      const std::size_t j = index_of_id_[e.id];
                      if (j >= B) out.push_back(static_cast<ParticleIndex>(j));
                  });
                  std::sort(out.begin() + static_cast<std::ptrdiff_t>(tail), out.end());
              });
    fill_half_list(B, B >= settings_.parallel_min_particles, threads,
                   [&](std::size_t i, std::vector<ParticleIndex>& out) {
                       append_half_row(x, rad, i, out);
                       // A sleeper of the halo also lists its neighbours outside the active block
                       // (found once, above): its force must be whole, the solver tests it for waking.
                       for (std::uint32_t q = outside_offsets_[i]; q < outside_offsets_[i + 1]; ++q)
                           out.push_back(outside_j_[q]);
                   });
    std::fill(pair_offsets.begin() + static_cast<std::ptrdiff_t>(B) + 1, pair_offsets.end(), pair_offsets[B]);
    pair_history.assign(static_cast<std::size_t>(width_) * pair_j.size(), PairHistory{0});
    // Reverse index over the active block (pairs into sleepers outside it are not indexed).
    for (std::size_t j = 0; j <= B; ++j) rev_offsets[j] = 0;
    for (const ParticleIndex j : pair_j)
        if (j < B) ++rev_offsets[j + 1];
    for (std::size_t j = 0; j < B; ++j) rev_offsets[j + 1] += rev_offsets[j];
    std::fill(rev_offsets.begin() + static_cast<std::ptrdiff_t>(B) + 1, rev_offsets.end(), rev_offsets[B]);
    rev_pair.resize(rev_offsets[B]);
    counts_.assign(rev_offsets.begin(), rev_offsets.begin() + static_cast<std::ptrdiff_t>(B));
    for (std::size_t k = 0; k < pair_j.size(); ++k)
        if (pair_j[k] < B) rev_pair[counts_[pair_j[k]]++] = static_cast<std::uint32_t>(k);
}

void NeighborLists::freeze_and_thaw(const Particles& p, std::vector<Carry>& unmatched_pairs,
                                    std::vector<Carry>& unmatched_walls)
{
    using Entry = detail::FrozenHistory::Entry;
    const std::size_t B = active_count_;
    const auto outside = [&](std::uint32_t i) { return i >= B && i < small_count_; };
    // Contacts whose two grains left the lists: their history is kept by id. (A carried contact
    // with history is touching, so it finds no list entry only when both bodies are outside.)
    for (const Carry& c : unmatched_pairs) {
        if (!outside(c.row) || !outside(c.col)) continue;
        Entry e;
        const std::uint32_t a = p.id[c.row], b = p.id[c.col];
        e.key = detail::FrozenHistory::pair_key(a, b);
        const double sign = a < b ? 1.0 : -1.0;  // stored with the lower id as the first body
        for (int k = 0; k < width_; ++k) e.h[k] = sign * c.h[k];
        frozen_.insert(e);
    }
    for (const Carry& c : unmatched_walls) {
        if (!outside(c.row)) continue;
        Entry e;
        e.key = detail::FrozenHistory::wall_key(p.id[c.row], static_cast<std::uint8_t>(c.col));
        for (int k = 0; k < width_; ++k) e.h[k] = c.h[k];
        frozen_.insert(e);
    }
    if (frozen_.empty()) return;
    // Grains that joined the active block take their frozen contacts back into the lists.
    bool any = false;
    for (std::size_t i = 0; i < B && !any; ++i) any = joined_[i] != 0;
    if (!any) return;
    Entry e;
    for (std::size_t i = 0; i < B; ++i) {
        const std::uint32_t idi = p.id[i];
        for (std::uint32_t k = pair_offsets[i]; k < pair_offsets[i + 1]; ++k) {
            const std::size_t j = pair_j[k];
            if (!joined_[i] && (j >= B || !joined_[j])) continue;
            const std::uint32_t idj = p.id[j];
            if (!frozen_.take(detail::FrozenHistory::pair_key(idi, idj), e)) continue;
            const double sign = idi < idj ? 1.0 : -1.0;
            PairHistory* h = pair_history.data() + static_cast<std::size_t>(width_) * k;
            for (int q = 0; q < width_; ++q) h[q] = static_cast<PairHistory>(sign * e.h[q]);
        }
        if (!joined_[i]) continue;
        for (std::uint32_t k = wall_offsets[i]; k < wall_offsets[i + 1]; ++k) {
            if (!frozen_.take(detail::FrozenHistory::wall_key(idi, wall_index[k]), e)) continue;
            std::copy(e.h, e.h + width_, wall_history.data() + static_cast<std::size_t>(width_) * k);
        }
    }
}

void NeighborLists::rebuild_sleeping(Particles& p, const std::vector<Wall>& walls, int threads)
{
    if (!carried_) carry_out_all();
    carried_ = false;
    // Sleepers do not move: only the active block and the large particles can have gone bad.
    const std::size_t checked = rescan_ ? small_count_ : active_count_;
    for (std::size_t i = 0; i < n_; ++i) {
        if (i == checked) i = small_count_;
        if (i >= n_) break;
        if (!p.position_m.col(static_cast<Eigen::Index>(i)).allFinite())
            throw NumericalError("non-finite position of particle " + std::to_string(p.id[i]) +
                                 " at a neighbour-list rebuild");
    }
    if (rescan_) {
        // After init() (or a load): the whole store is sorted once, as without sleeping, and every
        // grain counts as part of the old active block; every listed contact may be frozen.
        build_grid_and_sort(p, threads);
        id_at_rebuild_ = p.id;
        active_count_ = small_count_;
        build_sleep_grid(p);
    } else {
        update_sleep_grid(p);
    }
    mark_halo(p, threads);
    arrange_blocks(p);
    if (rescan_) std::fill(joined_.begin(), joined_.end(), 1);
    rescan_ = false;
    build_pairs_sleeping(p, threads);
    build_walls(p, walls, threads);
    build_large(p);
    find_isolated(p, walls);
    for (std::size_t i = 0; i < active_count_; ++i)
        reference_position_.col(static_cast<Eigen::Index>(i)) = p.position_m.col(static_cast<Eigen::Index>(i));
    for (std::size_t i = small_count_; i < n_; ++i)
        reference_position_.col(static_cast<Eigen::Index>(i)) = p.position_m.col(static_cast<Eigen::Index>(i));
    unmatched_pairs_.clear();
    unmatched_walls_.clear();
    merge(carry_pairs_, pair_offsets, pair_j, pair_history, &unmatched_pairs_);
    merge(carry_large_, large_offsets, large_j, large_history);
    merge_walls(carry_walls_, &unmatched_walls_);
    freeze_and_thaw(p, unmatched_pairs_, unmatched_walls_);
    ++stats_.full_rebuilds;
}

}  // namespace cratersim::sim
