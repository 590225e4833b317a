// SPDX-License-Identifier: MIT
// The `cratersim` command line: registers the subcommands and maps errors to exit codes
// (0 success, 1 failure, 2 bad input). Errors go to stderr as `cratersim: error: ...`.
#include <cstdio>
#include <exception>
#include <string>

#include "app/command.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/version.h"

namespace {

constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

void print_error(const std::string& message) { std::fprintf(stderr, "cratersim: error: %s\n", message.c_str()); }

}  // namespace

int main(int argc, char** argv)
{
    using namespace cratersim;
    CLI::App cli{"cratersim: impact cratering in granular media (DEM, crater morphology, rendering).\n"
                 "Without a subcommand, runs the main job on the embedded default scene.",
                 "cratersim"};
    cli.require_subcommand(0, 1);
    cli.set_version_flag("--version", std::string(kVersion) + " (" + kGitHash + ")");
    bool verbose = false, quiet = false;
    cli.add_flag("-v,--verbose", verbose, "Print debug messages on stderr");
    cli.add_flag("-q,--quiet", quiet, "Print only errors on stderr");

    app::Registry commands;
    app::add_check_command(cli, commands);
    app::add_info_command(cli, commands);
    app::add_render_command(cli, commands);
    app::add_analyze_command(cli, commands);
    app::add_morphology_report_command(cli, commands);
    app::add_bench_command(cli, commands);
    app::add_bed_command(cli, commands);

    try {
        cli.parse(argc, argv);
    } catch (const CLI::Success& e) {  // --help, --version
        return cli.exit(e);
    } catch (const CLI::ParseError& e) {
        print_error(e.what());
        std::fprintf(stderr, "Run 'cratersim --help' for usage.\n");
        return kExitBadInput;
    }
    if (verbose) set_log_level(LogLevel::Debug);
    if (quiet) set_log_level(LogLevel::Error);

    try {
        for (const auto& c : commands)
            if (c.subcommand->parsed()) return c.run();
        return app::run_default_job();
    } catch (const InputError& e) {
        for (const auto& d : e.diagnostics()) print_error(d.to_string());
        return kExitBadInput;
    } catch (const IoError& e) {
        print_error(e.what());
        return kExitFailure;
    } catch (const RenderError& e) {
        print_error(e.what());
        return kExitFailure;
    } catch (const NumericalError& e) {
        print_error(e.what());
        return kExitFailure;
    } catch (const std::exception& e) {
        print_error(std::string("internal error: ") + e.what());
        return kExitFailure;
    }
}
