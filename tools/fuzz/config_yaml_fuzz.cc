// Config YAML onto the structs of the pipeline, simulation and landing configs (the one
// loader every config goes through, with each struct's Validate()).

#include <string>

#include "core/config.h"
#include "landing/landing_map.h"
#include "sim/flight_config.h"
#include "tools/fuzz/fuzz_input.h"
#include "tools/pipeline_config.h"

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
  Apply<perch::tools::PipelineConfig>(text);
  Apply<perch::sim::SimulationConfig>(text);
  Apply<perch::landing::CloudLandingConfig>(text);
  return 0;
}
