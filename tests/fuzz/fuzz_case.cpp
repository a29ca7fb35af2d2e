// Fuzzes the case loader: parse_case on arbitrary text with --set overrides taken from the
// input. The input is the case text, optionally followed by a NUL byte and override lines
// ("key.path=value", one per line). A CaseError is the loader doing its job; any other
// exception, a crash, a sanitizer report or a hang is a bug. A case that loads must also
// resolve to JSON that loads back to the same resolved case.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_input.h"
#include "io/case.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  const std::string text = input.substr(0, nul);
  std::vector<std::string> overrides;
  if (nul != std::string::npos) {
    const std::string rest = input.substr(nul + 1);
    for (std::size_t at = 0; at <= rest.size();) {
      const std::size_t nl = std::min(rest.find('\n', at), rest.size());
      overrides.push_back(rest.substr(at, nl - at));
      at = nl + 1;
    }
  }

  sph::io::Case c;
  try {
    c = sph::io::parse_case(text, "fuzz.json", overrides);
  } catch (const sph::io::CaseError&) {
    return 0;
  }
  const std::string resolved = sph::io::resolved_json(c, R"({"program": "fuzz"})");
  (void)sph::io::describe_parameters(c);
  (void)sph::io::particle_count(c.scene);
  try {
    const sph::io::Case again = sph::io::parse_case(resolved, "resolved.json");
    if (sph::io::resolved_json(again, R"({"program": "fuzz"})") != resolved)
      sph::fuzz::fail("the resolved case does not read back to itself:\n" + resolved);
  } catch (const sph::io::CaseError& e) {
    sph::fuzz::fail(std::string("the resolved case does not load: ") + e.what() + "\n" + resolved);
  }
  return 0;
}
