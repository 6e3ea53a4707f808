#include "tools/command.h"

#include "core/error.h"

namespace perch::tools {

int RunCommand(const CommandRunner& run, std::ostream& err) {
  try {
    return run();
  } catch (const core::InputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const core::DegenerateInputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitDegenerate;
  } catch (const core::OutputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitOutputError;
  } catch (const std::exception& e) {
    err << "internal error: " << e.what() << "\n";
    return kExitInternalError;
  }
}

}  // namespace perch::tools
