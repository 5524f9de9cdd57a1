// vgrade validate: check a job file (keys, values, referenced files, placement) without
// slicing or writing anything.
#include <cstdio>
#include <memory>

#include "io/job_file.hpp"
#include "pipeline/job_runner.hpp"
#include "tools/commands.hpp"

namespace vgrade::cli {

void add_validate_command(CLI::App& app, Context& ctx) {
  auto path = std::make_shared<std::string>();
  auto quick = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "validate",
      "Check a job file without running it: every key and value, the mesh, image and volume\n"
      "files it names, and (unless --syntax-only) that its meshes load and its children\n"
      "can be placed on their parents, that the layer count fits, that every expression\n"
      "compiles and that the distance grids fit the voxel budget (nothing is sliced or\n"
      "built). Exit 0 when valid, 2 with the first error otherwise.");
  cmd->add_option("file", *path, "Job file (JSON)")->required();
  cmd->add_flag("--syntax-only", *quick, "Only parse and validate the JSON (no mesh loading)");
  cmd->callback([path, quick, &ctx] {
    const io::Job job = io::load_job(*path);
    std::size_t warnings = 0;
    if (!*quick) {
      std::vector<std::string> w;
      pipeline::check_job(job, &w);
      for (const auto& s : w) warn(s);
      warnings = w.size();
    }
    std::printf("%s: valid job '%s' (%zu parts, %zu channels%s)\n", path->c_str(),
                job.name.c_str(), job.parts.size(), job.channels.size(),
                warnings ? ", with warnings" : "");
    ctx.exit_code = 0;
  });
}

}  // namespace vgrade::cli
