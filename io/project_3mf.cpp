// 3MF projects (io/project_3mf.hpp): the reader is the 3MF module, loaded on first use
// (io/project_3mf_module.hpp).
#include "io/project_3mf.hpp"

#include "core/module_loader.hpp"
#include "io/project_3mf_module.hpp"

#ifndef VGRADE_VERSION
#error "VGRADE_VERSION must be defined (io/CMakeLists.txt)"
#endif

namespace vgrade::io {

namespace {

#ifdef VGRADE_3MF_LINKED

const Project3mfModule* load_module() { return vgrade_3mf_module(); }

#else

const Project3mfModule* load_module() {
  return static_cast<const Project3mfModule*>(load_vgrade_module(
      VGRADE_MODULE_SPEC(VGRADE_3MF, "3MF module", "vgrade_3mf_module",
                         "reading 3MF files needs", &project_3mf_module_loaded)));
}

#endif

LazyModule<Project3mfModule> g_module{load_module};

}  // namespace

bool project_3mf_module_loaded() { return g_module.loaded(); }

std::string_view to_string(ProjectObjectKind kind) {
  switch (kind) {
    case ProjectObjectKind::Model:
      return "model";
    case ProjectObjectKind::Modifier:
      return "modifier";
    case ProjectObjectKind::Negative:
      return "negative";
    case ProjectObjectKind::SupportBlocker:
      return "support-blocker";
    case ProjectObjectKind::SupportEnforcer:
      return "support-enforcer";
    case ProjectObjectKind::Support:
      return "support";
    case ProjectObjectKind::Other:
      return "other";
  }
  return "model";
}

const ProjectObject* Project3mf::find(std::string_view name) const {
  for (const ProjectObject& o : objects)
    if (o.name == name) return &o;
  return nullptr;
}

Project3mf read_3mf_project(const std::filesystem::path& path) { return g_module.get().read(path); }

Project3mf read_3mf_project(std::string_view bytes, const std::string& file) {
  return g_module.get().read(bytes, file);
}

}  // namespace vgrade::io
