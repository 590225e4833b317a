// SPDX-License-Identifier: MIT
// The vectorised batch law against the scalar law, bit for bit: every lane of
// detail::evaluate_contact_batch (whichever instruction set the loader picked) must give the bits of
// detail::contact_law, for every law of the slot tables (normal x rolling), sticking and sliding contacts, capped and uncapped
// rolling springs, and a batch length that leaves a remainder after the vector lanes.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "sim/detail/contact_batch.h"
#include "sim/detail/contact_law.h"
#include "sim/detail/distance_pass.h"
#include "sim_test_util.h"

namespace cratersim::sim {
namespace {

using detail::ContactBatch;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The scalar law (the reference) for a law and update flag chosen at run time.
template <bool kWall>
void scalar_law(const ContactModel& model, bool update, const PairParams& p, const detail::ContactInput& c,
                double* hist, double dt, detail::ContactOutput& o)
{
    with_contact_model(model, [&](auto law) {
        update ? detail::contact_law<decltype(law), kWall, true>(p, c, hist, dt, o)
               : detail::contact_law<decltype(law), kWall, false>(p, c, hist, dt, o);
    });
}

// The table of a law: the paper's sand and steel, Hooke at 1 m/s.
ContactTable table_for(const ContactModel& m)
{
    return test::basic_config(0.6, 0.5, 0.3, m.rolling, 2e-6, m.normal, 1.0).contacts;
}

TEST(ContactBatch, EveryLaneGivesTheScalarLawBitForBit)
{
    const double dt = 2e-6;
    std::mt19937_64 rng(12111);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (const ContactModel& model : test::all_contact_models())
        for (const bool update : {true, false}) {
            SCOPED_TRACE(describe(model));
            const ContactTable table = table_for(model);
            const PairParams& p = table.params(0, 0);
            const int width = history_width(model);
            const int n = ContactBatch::kCapacity - 5;  // vector lanes and a remainder
            ContactBatch b;
            std::vector<double> hist_in(6 * static_cast<std::size_t>(n));
            for (int l = 0; l < n; ++l) {
                const double ri = 1.05e-3 + 0.2e-3 * (1 + u(rng)), rj = 1.05e-3 + 0.2e-3 * (1 + u(rng));
                double d[3] = {u(rng), u(rng), u(rng)};
                const double norm = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                const double r = (ri + rj) * (1.0 - 1e-3 * (1.0 + u(rng)));  // overlap up to 0.2 %
                b.r2[l] = 0.0;
                for (int k = 0; k < 3; ++k) {
                    b.d[k][l] = d[k] / norm * r;
                    b.r2[l] += b.d[k][l] * b.d[k][l];
                    b.vr[k][l] = 0.05 * u(rng);
                    b.wi[k][l] = l % 7 == 0 ? 0.0 : 20.0 * u(rng);  // some without rolling
                    b.wj[k][l] = l % 7 == 0 ? b.wi[k][l] : 20.0 * u(rng);
                }
                b.ri[l] = ri;
                b.rj[l] = rj;
                const double mi = 2600.0 * 4.18879 * ri * ri * ri, mj = 2600.0 * 4.18879 * rj * rj * rj;
                b.mi[l] = mi;
                b.mj[l] = mj;
                detail::set_lane_params(b, l, p);
                // Small and large springs: sticking and sliding, capped and uncapped rolling.
                const double scale = l % 3 == 0 ? 1e-5 : 1e-8;
                for (int k = 0; k < 6; ++k) {
                    hist_in[6 * static_cast<std::size_t>(l) + static_cast<std::size_t>(k)] =
                        (k < 3 ? scale : (l % 2 == 0 ? 1e-4 : 1e-10)) * u(rng);
                    b.hist[k][l] = hist_in[6 * static_cast<std::size_t>(l) + static_cast<std::size_t>(k)];
                }
            }
            detail::evaluate_contact_batch(model, update, b, n, dt);
            int compared = 0;
            for (int l = 0; l < n; ++l) {
                // The solver's scalar setup and law.
                const double r = std::sqrt(b.r2[l]);
                const double inv_r = 1.0 / r;
                detail::ContactInput c;
                for (int k = 0; k < 3; ++k) {
                    c.en[k] = b.d[k][l] * inv_r;
                    c.vr[k] = b.vr[k][l];
                    c.wi[k] = b.wi[k][l];
                    c.wj[k] = b.wj[k][l];
                }
                c.r = r;
                c.deltan = (b.ri[l] + b.rj[l]) - r;
                c.ri = b.ri[l];
                c.rj = b.rj[l];
                c.reff = c.ri * c.rj / (c.ri + c.rj);
                c.meff = b.mi[l] * b.mj[l] / (b.mi[l] + b.mj[l]);
                double hist[6];
                std::copy_n(hist_in.data() + 6 * l, 6, hist);
                detail::ContactOutput o;
                scalar_law<false>(model, update, p, c, hist, dt, o);
                for (int k = 0; k < 3; ++k) {
                    EXPECT_TRUE(same_bits(b.f[k][l], o.f[k])) << "lane " << l << " f" << k;
                    EXPECT_TRUE(same_bits(b.ti[k][l], o.ti[k])) << "lane " << l << " ti" << k;
                    EXPECT_TRUE(same_bits(b.tj[k][l], o.tj[k])) << "lane " << l << " tj" << k;
                }
                for (int k = 0; k < width; ++k)
                    EXPECT_TRUE(same_bits(b.hist[k][l], hist[k])) << "lane " << l << " h" << k;
                ++compared;
            }
            EXPECT_EQ(compared, n);
        }
}

// The wall batch against the scalar wall law, bit for bit, for every law, sticking and
// sliding contacts, capped and uncapped rolling springs.
TEST(ContactBatch, EveryWallLaneGivesTheScalarWallLawBitForBit)
{
    const double dt = 2e-6;
    std::mt19937_64 rng(777);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (const ContactModel& model : test::all_contact_models())
        for (const bool update : {true, false}) {
            SCOPED_TRACE(describe(model));
            const ContactTable table = table_for(model);
            const PairParams& p = table.params(0, 1);
            const int width = history_width(model);
            const int n = detail::WallBatch::kCapacity - 3;
            detail::WallBatch b;
            std::vector<double> hist_in(6 * static_cast<std::size_t>(n));
            for (int l = 0; l < n; ++l) {
                const double ri = 1.05e-3 + 0.2e-3 * (1 + u(rng));
                double e[3] = {u(rng), u(rng), u(rng)};
                const double norm = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
                b.r[l] = ri * (1.0 - 1e-3 * (1.0 + u(rng)));
                b.deltan[l] = ri - b.r[l];
                for (int k = 0; k < 3; ++k) {
                    b.en[k][l] = e[k] / norm;
                    b.v[k][l] = 0.05 * u(rng);
                    b.w[k][l] = l % 5 == 0 ? 0.0 : 20.0 * u(rng);
                }
                b.ri[l] = ri;
                b.mi[l] = 2600.0 * 4.18879 * ri * ri * ri;
                detail::set_lane_params(b, l, p);
                const double scale = l % 3 == 0 ? 1e-5 : 1e-8;
                for (int k = 0; k < 6; ++k) {
                    hist_in[6 * static_cast<std::size_t>(l) + static_cast<std::size_t>(k)] =
                        (k < 3 ? scale : (l % 2 == 0 ? 1e-4 : 1e-10)) * u(rng);
                    b.hist[k][l] = hist_in[6 * static_cast<std::size_t>(l) + static_cast<std::size_t>(k)];
                }
            }
            detail::evaluate_wall_batch(model, update, b, n, dt);
            for (int l = 0; l < n; ++l) {
                detail::ContactInput c;
                for (int k = 0; k < 3; ++k) {
                    c.en[k] = b.en[k][l];
                    c.vr[k] = b.v[k][l];
                    c.wi[k] = b.w[k][l];
                    c.wj[k] = 0.0;
                }
                c.r = b.r[l];
                c.deltan = b.deltan[l];
                c.ri = b.ri[l];
                c.rj = 0.0;
                c.reff = b.ri[l];
                c.meff = b.mi[l];
                double hist[6];
                std::copy_n(hist_in.data() + 6 * l, 6, hist);
                detail::ContactOutput o;
                scalar_law<true>(model, update, p, c, hist, dt, o);
                for (int k = 0; k < 3; ++k) {
                    EXPECT_TRUE(same_bits(b.f[k][l], o.f[k])) << "lane " << l << " f" << k;
                    EXPECT_TRUE(same_bits(b.ti[k][l], o.ti[k])) << "lane " << l << " ti" << k;
                }
                for (int k = 0; k < width; ++k)
                    EXPECT_TRUE(same_bits(b.hist[k][l], hist[k])) << "lane " << l << " h" << k;
            }
        }
}

// The AVX-512 distance pass against the scalar one: the same touching pairs appended in the same
// order with the same bits, the same flags, the same histories reset, and the cursor stopping only
// where the batch is full, over a random half list with rows of 0 to 12 pairs, a share of pairs
// from another range (left alone by both), frozen pairs (scattered, and whole rows of them), pairs
// that just separated, and NaN positions.
TEST(DistancePass, VectorPassGivesTheScalarPassBitForBit)
{
    const detail::DistancePassFn fast = detail::distance_pass_avx512();
    if (fast == nullptr) GTEST_SKIP() << "no AVX-512 on this CPU";
    std::mt19937_64 rng(4242);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const std::size_t n_particles = 700, rows_used = 600;
    std::vector<double> x(3 * n_particles), radius(n_particles), v(3 * n_particles), w(3 * n_particles);
    for (std::size_t i = 0; i < n_particles; ++i) {
        // Grains of 2.1-2.9 mm diameter in a 24 mm box: many touch, most do not.
        for (int d = 0; d < 3; ++d) x[3 * i + d] = 0.024 * u(rng);
        radius[i] = 1.05e-3 + 0.4e-3 * u(rng);
    }
    std::vector<std::uint32_t> offsets{0}, cols, rows;
    for (std::size_t i = 0; i < rows_used; ++i) {
        const int len = static_cast<int>(13 * u(rng));
        for (int c = 0; c < len; ++c) {
            // Mostly near neighbours (so that a good share touch), some at random, in j order.
            const std::size_t j = std::min(
                n_particles - 1, i + 1 + static_cast<std::size_t>(c) + static_cast<std::size_t>(100 * u(rng) * u(rng)));
            cols.push_back(static_cast<std::uint32_t>(j));
            rows.push_back(static_cast<std::uint32_t>(i));
        }
        std::sort(cols.end() - len, cols.end());
        offsets.push_back(static_cast<std::uint32_t>(cols.size()));
    }
    // Put particles close to their list neighbours so that about a third of the pairs touch.
    for (std::size_t k = 0; k < cols.size(); k += 3) {
        const std::size_t i = rows[k], j = cols[k];
        for (int d = 0; d < 3; ++d)
            x[3 * j + d] = x[3 * i + d] + (d == 0 ? 0.8 : 0.3) * (radius[i] + radius[j]) * (u(rng) - 0.5);
    }
    // A NaN position counts as touching (!(r2 >= rsum^2)), in both passes.
    for (std::size_t r = 10; r < 600; r += 97)
        if (offsets[r + 1] > offsets[r] && cols[offsets[r]] < 560) x[3 * cols[offsets[r]] + 1] = std::nan("");
    const int width = 6;
    std::vector<PairHistory> history(width * cols.size());
    std::vector<detail::PairLive> live(cols.size());
    for (std::size_t k = 0; k < cols.size(); ++k) {
        // A tenth frozen (two sleeping grains): skipped, flag and history kept, touching or not.
        const double draw = u(rng);
        live[k] = draw < 0.1    ? detail::PairLive::Frozen
                  : draw < 0.45 ? detail::PairLive::Maybe
                                : detail::PairLive::Zero;
        for (int c = 0; c < width; ++c)
            history[width * k + c] = live[k] != detail::PairLive::Zero ? static_cast<PairHistory>(u(rng)) : 0.0f;
    }
    // Rows wholly frozen, as in the deep halo of a sleeping bed: whole blocks of eight pairs that
    // the vector pass skips, one of them the pass's last, partial block (rows 590-599).
    for (const auto& [first, last] : {std::pair<std::size_t, std::size_t>{200, 260}, {590, 600}})
        for (std::uint32_t k = offsets[first]; k < offsets[last]; ++k) live[k] = detail::PairLive::Frozen;
    struct Run {
        std::vector<PairHistory> history;
        std::vector<detail::PairLive> live;
        std::vector<std::uint32_t> row, col, pair, stops;
        std::vector<double> d0, d1, d2, r2;
    };
    const std::uint32_t range_end = 560;  // pairs with j >= 560 belong to another range
    auto run = [&](detail::DistancePassFn pass) {
        Run r{history, live, {}, {}, {}, {}, {}, {}, {}, {}};
        detail::DistanceRows q;
        q.offsets = offsets.data();
        q.cols = cols.data();
        q.rows = rows.data();
        q.x = x.data();
        q.count = n_particles;
        q.radius = radius.data();
        q.v = v.data();
        q.w = w.data();
        q.history = r.history.data();
        q.live = r.live.data();
        q.width = width;
        q.range_end = range_end;
        q.last_pair = static_cast<std::uint32_t>(cols.size() - 1);
        detail::DistanceCursor cursor{3, offsets[3]};  // a range that does not start at row 0
        detail::ContactBatch b;
        while (true) {
            const int n = pass(q, cursor, rows_used, b, 0);
            EXPECT_LE(n, detail::ContactBatch::kCapacity);
            for (int l = 0; l < n; ++l) {
                r.row.push_back(b.row[l]);
                r.col.push_back(b.col[l]);
                r.pair.push_back(b.pair[l]);
                r.d0.push_back(b.d[0][l]);
                r.d1.push_back(b.d[1][l]);
                r.d2.push_back(b.d[2][l]);
                r.r2.push_back(b.r2[l]);
                // Every row before the cursor is complete: no later pair of the pass is in one.
                EXPECT_LE(b.row[l], cursor.i);
            }
            if (cursor.i >= rows_used) break;
            r.stops.push_back(static_cast<std::uint32_t>(cursor.i));
        }
        return r;
    };
    const Run a = run(&detail::distance_pass_scalar), b = run(fast);
    ASSERT_GT(a.pair.size(), 300u);
    ASSERT_EQ(a.pair, b.pair);
    EXPECT_EQ(a.row, b.row);
    EXPECT_EQ(a.col, b.col);
    for (std::size_t l = 0; l < a.pair.size(); ++l) {
        EXPECT_TRUE(same_bits(a.d0[l], b.d0[l]) && same_bits(a.d1[l], b.d1[l]) && same_bits(a.d2[l], b.d2[l]) &&
                    same_bits(a.r2[l], b.r2[l]))
            << "contact " << l;
        EXPECT_LT(a.col[l], range_end);
    }
    EXPECT_TRUE(a.live == b.live);
    EXPECT_EQ(std::memcmp(a.history.data(), b.history.data(), a.history.size() * sizeof(PairHistory)), 0);
    // The passes did something to check: pairs reset, and cross pairs' flags and history kept.
    std::size_t reset = 0, kept_cross = 0, kept_frozen = 0;
    for (std::size_t k = offsets[3]; k < cols.size(); ++k) {
        if (live[k] == detail::PairLive::Frozen) {
            EXPECT_EQ(a.live[k], detail::PairLive::Frozen);
            for (int c = 0; c < width; ++c) EXPECT_EQ(a.history[width * k + c], history[width * k + c]);
            ++kept_frozen;
        }
        if (live[k] == detail::PairLive::Maybe && a.live[k] == detail::PairLive::Zero) {
            ++reset;
            for (int c = 0; c < width; ++c) EXPECT_EQ(a.history[width * k + c], 0.0);
        }
        if (cols[k] >= range_end && a.live[k] == live[k] && a.history[width * k] == history[width * k]) ++kept_cross;
        if (cols[k] >= range_end) {
            EXPECT_EQ(a.live[k], live[k]);
        }
    }
    EXPECT_GT(reset, 10u);
    EXPECT_GT(kept_cross, 5u);
    EXPECT_GT(kept_frozen, 400u);
    for (std::size_t l = 0; l < a.pair.size(); ++l)
        EXPECT_NE(live[a.pair[l]], detail::PairLive::Frozen) << "contact " << l;
    // Rows 0-2 are outside the range: untouched.
    for (std::size_t k = 0; k < offsets[3]; ++k) EXPECT_EQ(a.live[k], live[k]);
}

}  // namespace
}  // namespace cratersim::sim
