// SPDX-License-Identifier: MIT
// The vectorised batch law against the scalar law, bit for bit: every lane of
// detail::evaluate_contact_batch (whichever instruction set the loader picked) must give the bits of
// detail::hertz_mindlin, for every rolling model, sticking and sliding contacts, capped and uncapped
// rolling springs, and a batch length that leaves a remainder after the vector lanes.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "sim/detail/contact_batch.h"
#include "sim/detail/contact_kernel.h"
#include "sim_test_util.h"

namespace cratersim::sim {
namespace {

using detail::ContactBatch;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(ContactBatch, EveryLaneGivesTheScalarLawBitForBit)
{
    const ContactTable table = test::basic_config(0.6, 0.5, 0.3, RollingModel::Epsd2, 2e-6).contacts;
    const PairParams& p = table.params(0, 0);
    const double dt = 2e-6;
    std::mt19937_64 rng(12111);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (const RollingModel model : {RollingModel::None, RollingModel::Cdt, RollingModel::Epsd2})
        for (const bool update : {true, false}) {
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
                b.mi[l] = 2600.0 * 4.18879 * ri * ri * ri;
                b.mj[l] = 2600.0 * 4.18879 * rj * rj * rj;
                b.sn_factor[l] = p.sn_factor;
                b.st_factor[l] = p.st_factor;
                b.kn_factor[l] = p.kn_factor;
                b.damping_factor[l] = p.damping_factor;
                b.friction[l] = p.friction;
                b.rolling_friction[l] = p.rolling_friction;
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
                c.meff = b.mi[l] * b.mj[l] / (b.mi[l] + b.mj[l]);
                double hist[6];
                std::copy_n(hist_in.data() + 6 * l, 6, hist);
                detail::ContactOutput o;
                switch (model) {
                    case RollingModel::None:
                        update ? detail::hertz_mindlin<RollingModel::None, false, true>(p, c, hist, dt, o)
                               : detail::hertz_mindlin<RollingModel::None, false, false>(p, c, hist, dt, o);
                        break;
                    case RollingModel::Cdt:
                        update ? detail::hertz_mindlin<RollingModel::Cdt, false, true>(p, c, hist, dt, o)
                               : detail::hertz_mindlin<RollingModel::Cdt, false, false>(p, c, hist, dt, o);
                        break;
                    case RollingModel::Epsd2:
                        update ? detail::hertz_mindlin<RollingModel::Epsd2, false, true>(p, c, hist, dt, o)
                               : detail::hertz_mindlin<RollingModel::Epsd2, false, false>(p, c, hist, dt, o);
                        break;
                }
                for (int k = 0; k < 3; ++k) {
                    EXPECT_TRUE(same_bits(b.f[k][l], o.f[k])) << "lane " << l << " f" << k;
                    EXPECT_TRUE(same_bits(b.ti[k][l], o.ti[k])) << "lane " << l << " ti" << k;
                    EXPECT_TRUE(same_bits(b.tj[k][l], o.tj[k])) << "lane " << l << " tj" << k;
                }
                for (int k = 0; k < width; ++k) EXPECT_TRUE(same_bits(b.hist[k][l], hist[k])) << "lane " << l << " h" << k;
                ++compared;
            }
            EXPECT_EQ(compared, n);
        }
}

}  // namespace
}  // namespace cratersim::sim
