// SPDX-License-Identifier: MIT
#include "pipeline/sweep_mpi.h"

#include <mpi.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <thread>
#include <utility>
#include <vector>

#include "core/errors.h"
#include "core/log.h"

namespace cratersim::pipeline {

namespace {

constexpr int kTagReport = 1;  // worker -> 0: {case finished (-1: none yet), outcome, wall in us}
constexpr int kTagAssign = 2;  // 0 -> worker: {case to run, or -1: no more}
constexpr auto kPoll = std::chrono::milliseconds(20);

using Message = std::array<std::int64_t, 3>;

/// Initialises MPI for its lifetime; finalises on the way out, also by an exception.
class MpiSession {
public:
    MpiSession()
    {
        int provided = 0;
        MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
        MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
        MPI_Comm_size(MPI_COMM_WORLD, &size_);
    }
    ~MpiSession() { MPI_Finalize(); }
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;
    int rank() const { return rank_; }
    int size() const { return size_; }

private:
    int rank_ = 0, size_ = 1;
};

/// Waits for a message without spinning (Open MPI's blocking receive polls a core at 100 %).
void receive(Message& m, int source, int tag, MPI_Status* status = nullptr)
{
    MPI_Request request;
    MPI_Irecv(m.data(), 3, MPI_INT64_T, source, tag, MPI_COMM_WORLD, &request);
    for (int done = 0;;) {
        MPI_Test(&request, &done, status ? status : MPI_STATUS_IGNORE);
        if (done) return;
        std::this_thread::sleep_for(kPoll);
    }
}

void send(const Message& m, int dest, int tag) { MPI_Send(m.data(), 3, MPI_INT64_T, dest, tag, MPI_COMM_WORLD); }

/// Threads for a case whose scene asks for all cores: the node's cores over the worker ranks on it.
int shared_threads()
{
    MPI_Comm node;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
    int local = 1;
    MPI_Comm_size(node, &local);
    int world_rank = 0, has_zero = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &world_rank);
    int is_zero = world_rank == 0 ? 1 : 0;
    MPI_Allreduce(&is_zero, &has_zero, 1, MPI_INT, MPI_MAX, node);
    MPI_Comm_free(&node);
    const int workers = std::max(1, local - has_zero);
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    return std::max(1, cores / workers);
}

void coordinate(const SweepPlan& plan, std::vector<std::size_t> pending, const SweepOptions& o, SweepObserver& observer,
                int size, SweepResult& r)
{
    CaseQueue queue(plan, std::move(pending), o.cache_dir);
    SummaryWriter summary(plan);
    std::vector<int> idle;
    int stopped_workers = 0;
    bool stopping = false;
    std::vector<std::chrono::steady_clock::time_point> t0(plan.cases.size());
    while (stopped_workers < size - 1) {
        bool busy = false;
        int flag = 0;
        MPI_Status st;
        MPI_Iprobe(MPI_ANY_SOURCE, kTagReport, MPI_COMM_WORLD, &flag, &st);
        if (flag) {
            busy = true;
            Message m{};
            MPI_Recv(m.data(), 3, MPI_INT64_T, st.MPI_SOURCE, kTagReport, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            if (m[0] >= 0) {
                const auto k = static_cast<std::size_t>(m[0]);
                const SweepCase& c = plan.cases.at(k);
                const double wall = static_cast<double>(m[2]) * 1e-6;
                queue.finished(k);
                const auto outcome = static_cast<CaseOutcome>(m[1]);
                if (outcome == CaseOutcome::Interrupted) {
                    stopping = r.interrupted = true;
                    observer.case_ended(c, "interrupted", "in its checkpoint", wall);
                } else {
                    std::string why;
                    const std::string state = case_state(plan, k, &why);
                    ++(state == "done" ? r.done : r.failed);
                    observer.case_ended(c, state == "done" ? "done" : "failed",
                                        "rank " + std::to_string(st.MPI_SOURCE) + (why.empty() ? "" : ": " + why),
                                        wall);
                }
                summary.changed(k);
                r.summary_path = summary.write();
            }
            idle.push_back(st.MPI_SOURCE);
        }
        if (!stopping && observer.stop_requested()) stopping = r.interrupted = true;
        while (!idle.empty()) {
            std::optional<std::size_t> k;
            if (!stopping) k = queue.next();
            if (!k && !stopping && !queue.empty()) break;  // a case waits for a bed in preparation
            const int w = idle.back();
            idle.pop_back();
            busy = true;
            if (!k) {
                send({-1, 0, 0}, w, kTagAssign);
                ++stopped_workers;
                continue;
            }
            ++r.ran;
            observer.case_started(plan.cases[*k], r.done + r.failed, r.total);
            send({static_cast<std::int64_t>(*k), 0, 0}, w, kTagAssign);
        }
        if (!busy) std::this_thread::sleep_for(kPoll);
    }
}

void work(const SweepPlan& plan, const SweepOptions& o, SweepObserver& observer, int threads_if_all)
{
    Message report{-1, 0, 0};
    while (true) {
        send(report, 0, kTagReport);
        Message assign{};
        receive(assign, 0, kTagAssign);
        if (assign[0] < 0) return;
        const auto k = static_cast<std::size_t>(assign[0]);
        SweepOptions wo = o;
        if (wo.threads < 0 && plan.cases.at(k).scene.run.threads == 0) wo.threads = threads_if_all;
        observer.case_started(plan.cases[k], 0, plan.cases.size());
        const auto t0 = std::chrono::steady_clock::now();
        std::string why;
        const CaseOutcome out = run_sweep_case(plan, k, wo, observer, &why);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (out != CaseOutcome::Interrupted)
            observer.case_ended(plan.cases[k], out == CaseOutcome::Done ? "done" : "failed", why, wall);
        report = {static_cast<std::int64_t>(k), static_cast<std::int64_t>(out), static_cast<std::int64_t>(wall * 1e6)};
        if (out == CaseOutcome::Interrupted) {  // stop here; rank 0 sends no more
            send(report, 0, kTagReport);
            Message last{};
            receive(last, 0, kTagAssign);
            return;
        }
    }
}

}  // namespace

bool started_by_mpi_launcher()
{
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK", "MPI_LOCALNRANKS"})
        if (std::getenv(v) != nullptr) return true;
    return false;
}

MpiSweepResult run_sweep_mpi(const SweepPlan& plan, const SweepOptions& o, SweepObserver& coordinator,
                             SweepObserver& worker)
{
    MpiSession mpi;
    MpiSweepResult out;
    out.rank = mpi.rank();
    out.size = mpi.size();
    if (mpi.size() == 1) {
        out.sweep = run_sweep(plan, o, coordinator);
        return out;
    }
    const int threads_if_all = shared_threads();
    if (mpi.rank() == 0) {
        SweepResult& r = out.sweep;
        r.total = plan.cases.size();
        try {
            prepare_sweep_folder(plan);
        } catch (const IoError& e) {
            log_error(e.what());
            MPI_Abort(MPI_COMM_WORLD, 1);
        }
        SweepState st = sweep_state(plan);
        r.done = st.done;
        r.failed = st.failed;
        coordinate(plan, std::move(st.pending), o, coordinator, mpi.size(), r);
        r.summary_path = write_sweep_summary(plan);
    } else {
        work(plan, o, worker, threads_if_all);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    return out;
}

}  // namespace cratersim::pipeline
