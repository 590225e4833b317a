// SPDX-License-Identifier: MIT
// `cratersim info`: read a run file and print what it holds.
#include <cstdio>
#include <memory>
#include <string>

#include "app/command.h"
#include "core/report.h"
#include "io/run_file.h"

namespace cratersim::app {

namespace {

struct InfoOptions {
    std::string run_path;
    bool json = false;
};

int info(const InfoOptions& o)
{
    const io::RunFile run = io::read_run_file(o.run_path);
    if (o.json) {
        Report r;
        r.add("run_file", o.run_path);
        r.append(io::summarize(run));
        std::fputs(r.to_json().c_str(), stdout);
        return 0;
    }
    std::printf("# run file %s\n%s", o.run_path.c_str(), io::summarize(run).to_text().c_str());
    return 0;
}

}  // namespace

void add_info_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<InfoOptions>();
    CLI::App* sub =
        cli.add_subcommand("info",
                           "Read a run file (HDF5) and summarise it: provenance, scene, grain counts and times, "
                           "trajectory, elevation map, crater metrics and classes");
    // No CLI11 existence check: read_run_file refuses a missing file with the same one-line
    // `FILE: reason` error (exit 2) as a truncated or foreign one.
    sub->add_option("run", o->run_path, "Run file (.h5)")->required();
    sub->add_flag("--json", o->json, "Print one JSON object on stdout");
    registry.push_back({sub, [o] { return info(*o); }});
}

}  // namespace cratersim::app
