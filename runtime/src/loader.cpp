#include "cornfusion/runtime/loader.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>

#include "cornfusion/runtime/registry.hpp"

namespace cornfusion::runtime {

std::vector<std::string> component_search_path() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("CORNFUSION_COMPONENT_PATH")) {
    std::string s(env);
    std::size_t start = 0;
    while (start <= s.size()) {
      const std::size_t end = s.find(':', start);
      const std::string d = s.substr(start, end == std::string::npos ? std::string::npos : end - start);
      if (!d.empty()) dirs.push_back(d);
      if (end == std::string::npos) break;
      start = end + 1;
    }
  }
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back((exe.parent_path().parent_path() / "lib" / "components").string());
  return dirs;
}

LoadReport load_component_libraries(const std::vector<std::string>& dirs) {
  static std::mutex mutex;
  static std::set<std::string> loaded_before;
  std::lock_guard<std::mutex> lock(mutex);
  LoadReport report;
  for (const auto& dir : dirs) {
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) continue;
    std::vector<std::filesystem::path> libs;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
      if (entry.path().extension() == ".so") libs.push_back(entry.path());
    }
    std::sort(libs.begin(), libs.end());
    for (const auto& lib : libs) {
      const std::string path = std::filesystem::weakly_canonical(lib, ec).string();
      if (!loaded_before.insert(path).second) continue;
      const std::size_t errors_before = ComponentRegistry::instance().errors().size();
      ComponentRegistry::instance().set_loading_library(path);
      void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL);
      ComponentRegistry::instance().set_loading_library("");
      if (!handle) {
        const char* err = dlerror();
        report.errors.push_back(path + ": " + (err ? err : "dlopen failed"));
        continue;
      }
      const auto& errors = ComponentRegistry::instance().errors();
      report.errors.insert(report.errors.end(), errors.begin() + static_cast<std::ptrdiff_t>(errors_before), errors.end());
      report.loaded.push_back(path);  // never dlclose'd: classes stay valid for the process's life
    }
  }
  return report;
}

}  // namespace cornfusion::runtime
