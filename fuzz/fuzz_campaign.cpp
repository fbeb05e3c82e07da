// libFuzzer target: arbitrary bytes as a campaign file and rows of its journal / runs.csv
// (study/campaign.hpp). The input is "CAMPAIGN\n%%\nROWS" (the rows one per line), or a campaign
// alone. Every rejection must be a pamctl::InputError. An accepted campaign must have runs whose
// settings can be drawn (first and last run; with a faults: section their faults too); an
// accepted row must read back as itself (with the fault and diagnosis columns of such a campaign).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <string>
#include <string_view>

#include "pamctl/control/plugin_loader.hpp"
#include "pamctl/error.hpp"
#include "pamctl/study/campaign.hpp"

namespace {
void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_campaign: accepted input breaks its contract: %s\n", what);
  std::abort();
}
}  // namespace

// A `plugins:` path in the input must never reach dlopen (plugin_loader.hpp).
extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  pamctl::allow_plugin_loading(false);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const std::size_t sep = in.find("\n%%\n");
  try {
    // A base given as a file resolves in a folder that does not exist: built-in and inline only.
    const pamctl::Campaign c =
        pamctl::parse_campaign(std::string(in.substr(0, sep)), "fuzz.yaml", "/nonexistent-pamctl-fuzz");
    check(c.run_count() >= 1 && !c.controllers.empty() && c.samples >= 1, "no runs");
    const auto first = pamctl::campaign_settings(c, 0);
    const auto last = pamctl::campaign_settings(c, c.run_count() - 1);
    check(first.size() == last.size(), "runs vary different keys");
    check(pamctl::campaign_run_id(c, c.run_count() - 1).controller == c.controllers.size() - 1, "run order");
    // A fault campaign (faults:): the last run is the last fault point's, and each run's fault
    // is drawn without a simulation.
    check(pamctl::campaign_run_id(c, c.run_count() - 1).fault == c.fault_points() - 1, "fault order");
    if (c.fdi) {
      const auto fp = pamctl::campaign_fault_point(c, c.run_count() - 1);
      check(c.faults.empty() || fp.fault == &c.faults.back(), "last fault case");
      check(fp.type == "none" || fp.type == "base" || !fp.scenario_faults.empty(), "fault scenario");
    }
    if (sep == std::string_view::npos) return 0;
    std::istringstream rows{std::string(in.substr(sep + 4))};
    std::string line;
    for (int n = 0; n < 64 && std::getline(rows, line); ++n) {
      try {
        const pamctl::CampaignRow r = pamctl::parse_campaign_row(c, line, "rows:" + std::to_string(n + 1));
        const std::string again = pamctl::campaign_csv_row(c, r);
        check(pamctl::campaign_csv_row(c, pamctl::parse_campaign_row(c, again, "again")) == again, "row round trip");
        check(r.index < c.run_count(), "row index");
      } catch (const pamctl::InputError&) {
      }
    }
  } catch (const pamctl::InputError& e) {
    if (std::getenv("PAMCTL_FUZZ_VERBOSE")) std::fprintf(stderr, "fuzz_campaign: InputError: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_campaign: not an InputError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
