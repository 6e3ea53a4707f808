#pragma once
// three.js, vendored into third_party/three/ by scripts/install_deps.sh and embedded in the
// binary at build time (cmake/EmbedThreeJs.cmake), so the HTML reports can inline it and
// open offline.

#include <string_view>

namespace perch::tools {

std::string_view ThreeModuleJs();         // build/three.module.min.js
std::string_view ThreeOrbitControlsJs();  // examples/jsm/controls/OrbitControls.js
std::string_view ThreeVersion();

}  // namespace perch::tools
