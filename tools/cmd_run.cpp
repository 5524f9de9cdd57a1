// vgrade run: a whole job file → G-code, report.json and previews.
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/format.hpp"
#include "core/parallel.hpp"
#include "io/job_file.hpp"
#include "pipeline/job_runner.hpp"
#include "render/figure.hpp"
#include "tools/commands.hpp"

namespace vgrade::cli {

namespace {

struct RunArgs {
  std::string job;
  std::string output_dir;
  std::string export_meshes;
  int threads = 0;
  bool no_previews = false;
  std::string format = "png";
  bool view = false;
  std::string grid_cache;
  bool progress = false;
  bool quiet = false;
  bool strict = false;
};

void run(const RunArgs& args, Context& ctx) {
  ThreadLimit limit(args.threads);
  const io::Job job = io::load_job(args.job);
  pipeline::RunOptions options;
  options.output_dir = args.output_dir;
  options.previews = !args.no_previews;
  options.picture_format = *render::parse_figure_format(args.format);  // checked by CLI11
  options.view = args.view;
  if (!args.export_meshes.empty()) options.export_meshes_dir = args.export_meshes;
  options.progress = terminal_progress(args.progress);
  options.grid_cache_dir = args.grid_cache;
  options.strict = args.strict;
  const pipeline::RunSummary s = pipeline::run_job(job, options);
  for (const std::string& w : s.warnings) warn(w);
  if (s.grid_file_errors > 0)
    warn(std::to_string(s.grid_file_errors) + " distance grids could not be written to " +
         args.grid_cache + " (the run is complete; they are built again next time)");
  if (ctx.json) {
    nlohmann::ordered_json j;
    j["ok"] = true;
    j["job"] = job.name;
    j["layers"] = s.layers;
    j["segments_planned"] = s.segments_planned;
    j["segments_graded"] = s.segments_graded;
    j["deposition_length_mm"] = s.deposition_length_mm;
    j["modulated_length_mm"] = s.modulated_length_mm;
    j["files"] = nlohmann::ordered_json::array();
    for (const auto& f : s.files) j["files"].push_back(f.string());
    j["warnings"] = s.warnings;
    j["timings_s"] = {{"load", s.timings.load_s},     {"slice", s.timings.slice_s},
                      {"plan", s.timings.plan_s},     {"fields", s.timings.fields_s},
                      {"grade", s.timings.grade_s},   {"write", s.timings.write_s}};
    if (!args.grid_cache.empty())
      j["grid_cache"] = {{"read", s.grid_files_read},
                         {"written", s.grid_files_written},
                         {"errors", s.grid_file_errors}};
    print_json(j.dump());
  } else if (!args.quiet) {
    std::string out = "vgrade run: " + job.name + ": " + std::to_string(s.layers) + " layers, " +
                      std::to_string(s.segments_planned) + " segments planned, " +
                      std::to_string(s.segments_graded) + " after grading, deposition ";
    append_fixed(out, s.deposition_length_mm / 1000.0, 3);
    out += " m, modulated ";
    append_fixed(out, s.modulated_length_mm / 1000.0, 3);
    out += " m\n  time: load ";
    append_fixed(out, s.timings.load_s, 3);
    out += " s, slice ";
    append_fixed(out, s.timings.slice_s, 3);
    out += " s, plan ";
    append_fixed(out, s.timings.plan_s, 3);
    out += " s, fields ";
    append_fixed(out, s.timings.fields_s, 3);
    out += s.timings.fields_s > 0.0 ? " s while planning, grade " : " s, grade ";
    append_fixed(out, s.timings.grade_s, 3);
    out += " s, write ";
    append_fixed(out, s.timings.write_s, 3);
    out += " s\n";
    if (!args.grid_cache.empty())
      out += "  grid cache " + args.grid_cache + ": " + std::to_string(s.grid_files_read) +
             " read, " + std::to_string(s.grid_files_written) + " written\n";
    for (const auto& f : s.files) out += "  wrote " + f.string() + "\n";
    std::fputs(out.c_str(), stdout);
  }
  ctx.exit_code = 0;
}

}  // namespace

void add_run_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "Run a job file: slice the build part, plan its toolpaths, build the fields, grade every\n"
      "segment and write <name>.gcode, report.json and previews/ into OUTDIR.");
  cmd->add_option("job", args->job, "Job file (JSON, see docs/job-format.md)")->required();
  cmd->add_option("-o,--output", args->output_dir,
                  "Output folder, created if missing. Its contents are replaced as one set\n"
                  "(a killed run leaves the previous set whole), so it must be new, empty or\n"
                  "an earlier run's output folder")
      ->required();
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--export-meshes", args->export_meshes,
                  "Also write every part as placed, job frame (the frame fields are in), binary "
                  "STL named after the part, into this folder");
  cmd->add_flag("--no-previews", args->no_previews,
                "Do not write previews/ (layer previews, overview, emboss maps)");
  cmd->add_option("--format", args->format,
                  "File format of the previews: png (default), svg or pdf, drawn alike")
      ->check(CLI::IsMember({"png", "svg", "pdf"}));
  cmd->add_flag("--view", args->view,
                "Also write view.html: the program in 3-D, coloured by any channel, with the "
                "placed child and settings meshes and the report's figures (see vgrade view)");
  cmd->add_option("--grid-cache", args->grid_cache,
                  "Keep distance grids in this folder between runs (read before building, "
                  "written after; outputs are the same with or without it)");
  cmd->add_flag("--progress", args->progress, "Show progress even when stderr is not a terminal");
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing on success");
  cmd->add_flag("--json", ctx.json,
                "Print one JSON object on stdout instead of the summary: ok, job, layers,\n"
                "segments, lengths, files, warnings, timings (an error too: ok false and its\n"
                "file, field, message)");
  cmd->add_flag("--strict", args->strict,
                "Treat every warning as an error: exit code 2 and nothing written");
  cmd->callback([args, &ctx] { run(*args, ctx); });
}

}  // namespace vgrade::cli
