#pragma once
/// \file module_loader.hpp
/// Loading one of vgrade's own plug-in modules (a MODULE library built from vgrade's sources,
/// e.g. the OpenVDB module libvgrade_vdb.so, the 3MF module libvgrade_3mf.so) with dlopen on
/// first use, so a process that never needs what the module links never maps it. The module
/// is looked for beside the library whose code asks for it (dladdr of `anchor`), then in the
/// install libdir; it must export `<prefix>_version` (returning the vgrade version it was
/// built for, which must be `version`) and `<prefix>` (returning its interface). Modules are
/// never closed: what they made may live until the process ends. LazyModule holds one
/// module's interface once loaded.

#include <atomic>
#include <mutex>
#include <string>

namespace vgrade {

/// Where and what to load.
struct ModuleSpec {
  std::string title;            ///< "OpenVDB module": for the error
  std::string file;             ///< the module's file name ("libvgrade_vdb.so")
  std::string install_libdir;   ///< absolute install libdir, looked in second
  std::string entry;            ///< entry point name; `<entry>_version` gives its version
  std::string version;          ///< the vgrade version the loading library was built for
  std::string purpose;          ///< "distance grids and volume fields need": for the error
  const void* anchor = nullptr; ///< an address in the loading library
};

/// The ModuleSpec of the module `vgrade_add_module(... PREFIX P ...)` (cmake/VgradeOptions.cmake)
/// built for the calling library, which that defines P_MODULE_FILE, P_INSTALL_LIBDIR and
/// VGRADE_VERSION for: VGRADE_MODULE_SPEC(VGRADE_EXR, "OpenEXR module", "vgrade_exr_module",
/// "reading and writing EXR files needs", &exr_module_loaded).
#define VGRADE_MODULE_SPEC(P, title, entry, purpose, anchor)                             \
  ::vgrade::ModuleSpec {                                                                 \
    title, P##_MODULE_FILE, P##_INSTALL_LIBDIR, entry, VGRADE_VERSION, purpose,          \
        reinterpret_cast<const void*>(anchor)                                            \
  }

/// A module's two entry points (C linkage, looked up with dlsym): `entry_version()`, the vgrade
/// version it was built with (VGRADE_VERSION), and `entry()`, its one `Impl`, which implements
/// `Interface`. At namespace scope in the module, after `Impl`'s definition.
#define VGRADE_MODULE_ENTRY_POINTS(entry, Interface, Impl)                               \
  extern "C" const char* entry##_version() { return VGRADE_VERSION; }                    \
  extern "C" const Interface* entry() {                                                  \
    static const Impl module;                                                            \
    return &module;                                                                      \
  }

/// The entry point's result. Throws InternalError naming every path tried and why it failed.
/// Not thread-safe: callers load once under their own lock.
const void* load_vgrade_module(const ModuleSpec& spec);

/// A module's interface, loaded by `load` on the first get() (thread-safe; a load that throws
/// is tried again by the next call). Meant as a namespace-scope object: constant-initialised.
template <typename Interface>
class LazyModule {
 public:
  using Loader = const Interface* (*)();
  explicit constexpr LazyModule(Loader load) : load_(load) {}

  const Interface& get() {
    if (const Interface* m = module_.load(std::memory_order_acquire)) return *m;
    std::lock_guard<std::mutex> lock(mutex_);
    if (const Interface* m = module_.load(std::memory_order_relaxed)) return *m;
    const Interface* m = load_();
    module_.store(m, std::memory_order_release);
    return *m;
  }
  /// True once get() has loaded it (never loads).
  bool loaded() const { return module_.load(std::memory_order_acquire) != nullptr; }

 private:
  Loader load_;
  std::atomic<const Interface*> module_{nullptr};
  std::mutex mutex_;
};

}  // namespace vgrade
