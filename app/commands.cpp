// SPDX-License-Identifier: MIT
// Subcommand bodies: thin calls into the libraries plus printing.
#include "app/commands.h"

#include <cstdio>

#include "core/report.h"
#include "core/scene.h"
#include "core/version.h"

namespace cratersim::app {

namespace {
Scene load(const std::string& path) { return path.empty() ? load_default_scene() : load_scene(path); }

std::string source_list(const Scene& s)
{
    std::string out;
    for (const auto& f : s.sources) out += (out.empty() ? "" : ", ") + f;
    return out;
}
}  // namespace

int check(const std::string& scene_path, bool json)
{
    const Scene scene = load(scene_path);
    const SceneDerived derived = derive(scene);
    Report r;
    r.add("scene_file", scene_path.empty() ? std::string("<default>") : scene_path);
    r.add("valid", true);
    r.add("resolved_from", source_list(scene));
    Report& d = r.child("derived");
    d = derived_report(derived);
    if (json) {
        Report& s = r.child("scene");
        s = scene_report(scene);
        std::fputs(r.to_json().c_str(), stdout);
        return 0;
    }
    std::printf("# scene %s: valid\n# resolved from: %s\n\n%s\n", scene_path.empty() ? "<default>" : scene_path.c_str(),
                source_list(scene).c_str(), to_toml(scene).c_str());
    std::printf("# derived\n%s", derived_report(derived).to_text().c_str());
    return 0;
}

}  // namespace cratersim::app
