// SPDX-License-Identifier: MIT
// The `cratersim` command line: subcommands, flags, and the mapping of errors to exit codes
// (0 success, 1 failure, 2 bad input). Errors go to stderr as `cratersim: error: ...`.
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "app/commands.h"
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
    CLI::App cli{"cratersim: impact cratering in granular media (DEM, crater morphology, rendering)", "cratersim"};
    cli.require_subcommand(0, 1);
    cli.set_version_flag("--version", std::string(kVersion) + " (" + kGitHash + ")");
    bool verbose = false, quiet = false;
    cli.add_flag("-v,--verbose", verbose, "Print debug messages on stderr");
    cli.add_flag("-q,--quiet", quiet, "Print only errors on stderr");

    std::string scene_path;
    bool json = false;
    CLI::App* check = cli.add_subcommand("check", "Resolve a scene against the paper's defaults, validate it, "
                                                  "and print it with its derived numbers (Fr, nu, Rayleigh time, ...)");
    check->add_option("scene", scene_path, "Scene file (TOML); default: the embedded default scene")
        ->check(CLI::ExistingFile);
    check->add_flag("--json", json, "Print one JSON object on stdout");

    try {
        cli.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return cli.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return cli.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return cli.exit(e);
    } catch (const CLI::ParseError& e) {
        print_error(e.what());
        std::fprintf(stderr, "Run 'cratersim --help' for usage.\n");
        return kExitBadInput;
    }
    if (verbose) set_log_level(LogLevel::Debug);
    if (quiet) set_log_level(LogLevel::Error);

    try {
        if (*check) return app::check(scene_path, json);
        // No subcommand: the main job on the embedded default scene.
        return app::check("", json);
    } catch (const InputError& e) {
        for (const auto& d : e.diagnostics()) print_error(d.to_string());
        return kExitBadInput;
    } catch (const IoError& e) {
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
