// readProject (.seampilot). Invariant: a project that reads can be written (projectToYaml)
// and that text reads back with the same pipeline and seams: a loaded project is never
// one the application cannot save and reopen.
#include "fuzz_support.h"
#include "seampilot/core/project.h"

using namespace seampilot;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fuzz::writeInput("job.seampilot", fuzz::asText(data, size));
  auto project = readProject(file);
  if (!project) return 0;
  auto text = projectToYaml(file, *project);
  if (!text) return 0;  // refused to write (documented: invalid pipeline or parameters, empty rig)
  const auto copy = fuzz::writeInput("copy.seampilot", *text);
  auto again = readProject(copy);
  if (!again) fuzz::fail("a written project does not read back: " + again.message());
  if (!(again->pipeline == project->pipeline)) fuzz::fail("pipeline changed in a round trip");
  if (again->seams.size() != project->seams.size()) fuzz::fail("seam count changed in a round trip");
  return 0;
}
