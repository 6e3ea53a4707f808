// Config YAML onto the simulation and landing config structs: the one loader every config
// goes through (core/config.h), with their Validate(). The pipeline config is left out to
// keep the sanitizer build to core, mapping, landing and sim (its sections go through
// the same loader).

#include <string>

#include "core/config.h"
#include "landing/landing_map.h"
#include "sim/flight_config.h"
#include "tools/fuzz/fuzz_input.h"

namespace {

template <class Config>
void Apply(const std::string& text) {
  perch::fuzz::ExpectInputErrorOrSuccess([&] {
    Config config;
    perch::core::ApplyConfigYaml(text, "fuzz.yaml", &config);
    perch::core::ConfigToYaml(config);
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Apply<perch::sim::SimulationConfig>(text);
  Apply<perch::landing::CloudLandingConfig>(text);
  return 0;
}
