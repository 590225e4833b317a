// SPDX-License-Identifier: MIT
// The `cratersim` command line: registers the subcommands and maps errors to exit codes
// (0 success, 1 failure, 2 bad input). Errors go to stderr as `cratersim: error: ...`.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <sys/auxv.h>
#include <sys/stat.h>
#include <unistd.h>

#include "app/command.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/output_file.h"
#include "core/version.h"

namespace {

constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

/// One line whatever the message holds: text quoted from an input file may carry newlines or
/// control characters; they are escaped (a problem per line is the rule every error follows).
void print_error(const std::string& message)
{
    std::string line;
    for (char c : message) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '\n') line += "\\n";
        else if (u < 0x20 || u == 0x7f) line += "?";
        else line += c;
    }
    std::fprintf(stderr, "cratersim: error: %s\n", line.c_str());
}

/// OpenMP threads that wait at a barrier sleep rather than spin, unless the user chose otherwise.
/// On a machine shared with other jobs a spinning thread takes the core from the thread it waits
/// for (measured: 2 threads on the 100k-grain bench, load 5.5 on 2 cores: 4e6 particle-steps/s
/// spinning, 8e6 sleeping); on an idle machine the cost is a few microseconds per barrier. libgomp
/// reads the setting only at start-up, hence the re-execution (once: the variable is then set).
/// Only when the running image is the file this process was started as (not under valgrind or
/// another loader, where /proc/self/exe is the tool).
void prefer_passive_openmp_wait(char** argv)
{
    if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
    const char* started_as = reinterpret_cast<const char*>(getauxval(AT_EXECFN));
    struct stat self {
    }, file{};
    if (started_as == nullptr || stat("/proc/self/exe", &self) != 0 || stat(started_as, &file) != 0 ||
        self.st_dev != file.st_dev || self.st_ino != file.st_ino)
        return;
    if (setenv("OMP_WAIT_POLICY", "passive", 0) != 0) return;
    execv("/proc/self/exe", argv);  // returns only on failure: carry on as we are
}

}  // namespace

int main(int argc, char** argv)
{
    using namespace cratersim;
    prefer_passive_openmp_wait(argv);
    // Temporaries being written are removed if the process is interrupted (SIGINT, SIGTERM).
    install_interrupt_cleanup();
    CLI::App cli{
        "cratersim: impact cratering in granular media (DEM, crater morphology, rendering).\n"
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
    app::add_compare_command(cli, commands);
    app::add_morphology_report_command(cli, commands);
    app::add_bench_command(cli, commands);
    app::add_bed_command(cli, commands);
    app::add_run_command(cli, commands);
    app::add_sweep_command(cli, commands);
    app::add_plot_command(cli, commands);
    app::add_study_command(cli, commands);

    try {
        cli.parse(argc, argv);
    } catch (const CLI::Success& e) {  // --help, --version
        return cli.exit(e);
    } catch (const CLI::ParseError& e) {
        // One line: the problem, then where the usage is.
        print_error(std::string(e.what()) + " (see 'cratersim --help')");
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
