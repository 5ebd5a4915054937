// Finding and loading component libraries (dlopen); no ament index, just a search path.
#pragma once

#include <string>
#include <vector>

namespace cornfusion::runtime {

/// The directories searched for component libraries, in order: $CORNFUSION_COMPONENT_PATH
/// (colon-separated), then <directory of the running executable>/../lib/components (which is
/// the build tree's lib/components and the install prefix's lib/components).
std::vector<std::string> component_search_path();

struct LoadReport {
  std::vector<std::string> loaded;  ///< libraries loaded now
  std::vector<std::string> errors;  ///< "file: dlerror text"
};

/// dlopen()s every *.so in `dirs` not loaded before (each registers its classes).
LoadReport load_component_libraries(const std::vector<std::string>& dirs);

}  // namespace cornfusion::runtime
