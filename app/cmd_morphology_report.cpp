// SPDX-License-Identifier: MIT
// `cratersim morphology-report`: the shape classifier's stability table on analytic craters.
#include <cstdio>
#include <memory>
#include <string>

#include "app/command.h"
#include "core/errors.h"
#include "core/output_file.h"
#include "morphology/stability.h"

namespace cratersim::app {

namespace {

struct ReportOptions {
    int variants = 24;
    unsigned seed = 12111;
    std::string csv_path;
    bool json = false;
};

int morphology_report(const ReportOptions& o)
{
    morphology::StabilityOptions so;
    so.variants = o.variants;
    so.seed = o.seed;
    if (!o.csv_path.empty()) check_output_file(o.csv_path, "--out");  // before the work
    const auto rows = morphology::run_stability(so);
    if (!o.csv_path.empty()) write_text_atomically(o.csv_path, morphology::stability_csv(rows));
    if (o.json) {
        std::printf("%s\n", morphology::stability_report(rows).to_json().c_str());
        return 0;
    }
    std::printf(
        "# shape-class stability: %d variants per case (rotation, 0.5x-4x resolution, roughness 0.2 d on 3 "
        "in 4, shift up to 3 d), seed %u\n",
        o.variants, o.seed);
    std::printf("%-27s %-13s %-13s %8s %9s %8s %8s %9s %9s\n", "case", "expected", "class", "margin", "unchanged",
                "m_min", "m_med", "area_err", "perim_err");
    for (const auto& r : rows)
        std::printf("%-27s %-13s %-13s %8.3f %8.1f%% %8.3f %8.3f %8.2f%% %8.2f%%%s\n", r.name.c_str(),
                    morphology::to_string(r.expected).c_str(), morphology::to_string(r.reference).c_str(),
                    r.reference_margin, 100.0 * r.fraction_unchanged, r.margin_min, r.margin_median,
                    100.0 * r.area_error, 100.0 * r.perimeter_error, r.near_boundary ? "  (boundary)" : "");
    return 0;
}

}  // namespace

void add_morphology_report_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<ReportOptions>();
    CLI::App* sub =
        cli.add_subcommand("morphology-report",
                           "Stability table of the crater shape classifier on analytic craters of every class "
                           "and on the class boundaries (rotated, resampled, roughened, shifted)");
    sub->add_option("--variants", o->variants, "Perturbed variants per case")->check(CLI::Range(1, 10000));
    sub->add_option("--seed", o->seed, "Random seed");
    sub->add_option("--out", o->csv_path, "Also write the table as CSV");
    sub->add_flag("--json", o->json, "Print one JSON object on stdout");
    registry.push_back({sub, [o] { return morphology_report(*o); }});
}

}  // namespace cratersim::app
