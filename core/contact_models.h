// SPDX-License-Identifier: MIT
// The contact law's sub-model slots, after LAMMPS's granular model: a law is one entry from each of
// four slots (normal, damping, tangential, rolling). Each slot is one table below; an entry declares
// its scene name, the coefficients it reads and the contact history it keeps, and the dispatch
// (with_contact_model) is generated from the tables. Adding a sub-model is one table entry plus its
// law in sim/detail/contact_law.h (docs/contact-model.md, section 10 "Sub-model slots").
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace cratersim {

/// Normal force: elastic spring (docs/contact-model.md, section 5).
enum class NormalModel { Hertz, Hooke };
/// Normal and tangential dashpots (section 5).
enum class DampingModel { Restitution };
/// Tangential force (section 6).
enum class TangentialModel { History };
/// Rolling resistance, as LIGGGHTS `rolling_friction` (section 8).
enum class RollingModel { None, Cdt, Epsd2 };

/// One entry of a slot table.
struct SubModel {
    std::string_view name;  ///< its value in the scene file
    std::string_view coefficients;  ///< the scene keys it reads, besides the materials
    int history = 0;  ///< contact history values it keeps per contact
    std::string_view summary;  ///< one line for messages and reports
};

/// The slot tables, one per enum, in enum order (kEntries[static_cast<int>(value)]).
template <class E>
struct SubModelSlot;

template <>
struct SubModelSlot<NormalModel> {
    static constexpr std::string_view kKey = "normal_model";
    static constexpr std::array<SubModel, 2> kEntries{{
        {"hertz", "", 0, "Hertz spring 4/3 E* sqrt(R* deltan) deltan (LIGGGHTS model hertz)"},
        {"hooke", "characteristic_velocity_m_s", 0,
         "linear spring kn = 16/15 sqrt(R*) E* (15 m* V^2 / (16 sqrt(R*) E*))^(1/5), kt = kn (LIGGGHTS model hooke)"},
    }};
};

template <>
struct SubModelSlot<DampingModel> {
    static constexpr std::string_view kKey = "damping_model";
    static constexpr std::array<SubModel, 1> kEntries{{
        {"restitution", "restitution", 0,
         "dashpots from the restitution coefficient, in the form of the normal law (LIGGGHTS's viscoelastic damping)"},
    }};
};

template <>
struct SubModelSlot<TangentialModel> {
    static constexpr std::string_view kKey = "tangential_model";
    static constexpr std::array<SubModel, 1> kEntries{{
        {"history", "friction", 3, "incremental spring with dashpot, Coulomb cap (LIGGGHTS tangential history)"},
    }};
};

template <>
struct SubModelSlot<RollingModel> {
    static constexpr std::string_view kKey = "rolling_model";
    static constexpr std::array<SubModel, 3> kEntries{{
        {"none", "", 0, "no rolling resistance"},
        {"cdt", "rolling_friction", 0, "constant directional torque mu_r kn deltan R* (LIGGGHTS rolling_friction cdt)"},
        {"epsd2", "rolling_friction", 3,
         "elastic-plastic spring kr = kt R*^2, capped at mu_r R* |Fn| (LIGGGHTS rolling_friction epsd2, Ai et al. "
         "2011)"},
    }};
};

template <class E>
constexpr const SubModel& sub_model(E m)
{
    return SubModelSlot<E>::kEntries[static_cast<std::size_t>(m)];
}

/// The scene name of a sub-model.
template <class E, class = decltype(SubModelSlot<E>::kKey)>
std::string to_string(E m)
{
    return std::string(sub_model(m).name);
}

/// Every entry of a slot, by scene name (for the scene reader).
template <class E>
std::vector<std::pair<std::string, E>> sub_model_names()
{
    std::vector<std::pair<std::string, E>> out;
    for (std::size_t i = 0; i < SubModelSlot<E>::kEntries.size(); ++i)
        out.emplace_back(std::string(SubModelSlot<E>::kEntries[i].name), static_cast<E>(i));
    return out;
}

/// A contact law: one entry per slot.
struct ContactModel {
    NormalModel normal = NormalModel::Hertz;
    DampingModel damping = DampingModel::Restitution;
    TangentialModel tangential = TangentialModel::History;
    RollingModel rolling = RollingModel::None;
    bool operator==(const ContactModel&) const = default;
};

/// History values per contact: the sum of the entries' (tangential first, then rolling).
constexpr int history_width(const ContactModel& m)
{
    return sub_model(m.normal).history + sub_model(m.damping).history + sub_model(m.tangential).history +
           sub_model(m.rolling).history;
}

/// "hertz, restitution damping, tangential history, rolling epsd2".
std::string describe(const ContactModel& m);

/// A contact law known at compile time: the solver's loops are instantiated once per law.
template <NormalModel kN, DampingModel kD, TangentialModel kT, RollingModel kR>
struct ContactLaw {
    static constexpr NormalModel kNormal = kN;
    static constexpr DampingModel kDamping = kD;
    static constexpr TangentialModel kTangential = kT;
    static constexpr RollingModel kRolling = kR;
    static constexpr ContactModel kModel{kN, kD, kT, kR};
    static constexpr int kHistory = history_width(kModel);
};

namespace detail {

template <class E, class F, std::size_t... kI>
[[gnu::always_inline]] inline void visit_slot(E m, F&& f, std::index_sequence<kI...>)
{
    ((static_cast<std::size_t>(m) == kI ? (f(std::integral_constant<E, static_cast<E>(kI)>{}), 0) : 0), ...);
}

template <class E, class F>
[[gnu::always_inline]] inline void visit_slot(E m, F&& f)
{
    visit_slot(m, std::forward<F>(f), std::make_index_sequence<SubModelSlot<E>::kEntries.size()>{});
}

}  // namespace detail

/// Calls f(ContactLaw<...>{}) with the law of `m`: the one dispatch, generated from the slot tables
/// (a switch per slot; the single-entry slots cost nothing). Inlined, so that a caller compiled for
/// a target (the batch's AVX2 clone) compiles the law for it too.
template <class F>
[[gnu::always_inline]] inline void with_contact_model(const ContactModel& m, F&& f)
{
    detail::visit_slot(
        m.normal, [&](auto n) __attribute__((always_inline)) {
            detail::visit_slot(
                m.damping, [&](auto d) __attribute__((always_inline)) {
                    detail::visit_slot(
                        m.tangential, [&](auto t) __attribute__((always_inline)) {
                            detail::visit_slot(
                                m.rolling, [&](auto r) __attribute__((always_inline)) {
                                    f(ContactLaw<decltype(n)::value, decltype(d)::value, decltype(t)::value,
                                                 decltype(r)::value>{});
                                });
                        });
                });
        });
}

}  // namespace cratersim
