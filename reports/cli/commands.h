#pragma once
/// One function per CLI verb; main.cpp only parses. Each returns the process exit code.

#include "reports/suite/registry.h"

#include <optional>
#include <string>
#include <vector>

namespace cl {

struct CommandArgs {
    std::string command_line;
    std::string scene, method, oracle, output, aov_dir;
    std::vector<std::string> sets, sweeps, inputs, truth_sets;
    int repeat = 0, seeds = 0; ///< study: 0 = the defaults
    std::string quality = "ci";
    bool refresh = false, json = false, all = false, no_progress = false;
    std::string image_a, image_b, mask, metric, maps_dir;
    std::optional<double> max_value, min_value;
    std::string export_to;
    std::string out_dir, junit, history;
    int jobs = 0;
    int last = 10;            ///< history: runs shown
    std::string record_bench; ///< history: a cl_bench summary to append as a run
    std::string shard;        ///< validate: "I/N", empty: the whole run
};

int cmd_render(const Registry& registry, const CommandArgs& a);
int cmd_reference(const Registry& registry, const CommandArgs& a);
int cmd_compare(const CommandArgs& a);
int cmd_plan(const Registry& registry, const CommandArgs& a);
int cmd_export(const CommandArgs& a);
int cmd_validate(const Registry& registry, const CommandArgs& a);
/// `crosslight merge R1 .. RN [--out R] [--junit J] [--history H]`: the shards of one run.
int cmd_merge(const CommandArgs& a);
int cmd_study(const Registry& registry, const CommandArgs& a);
int cmd_accept(const CommandArgs& a);
/// `crosslight history [--history H] [--json] [--last N]`: each comparison's values over the
/// last N runs, read-only (a missing history is an error, never created). With
/// `--record-bench FILE` it appends cl_bench's ratios as one run instead (bench_run).
int cmd_history(const CommandArgs& a);
/// `crosslight methods [METHOD] [--json]`: every method's knobs from their declarations.
int cmd_methods(const Registry& registry, const CommandArgs& a);

} // namespace cl
