// The campaign's support check (src/study/campaign_check.cpp) on several threads: the complaint is
// the first in controller order, the same as on one thread, whichever controller's check ends
// first; a refused 'set' names its line; an MPI rank's copy is read without the check.
#include <gtest/gtest.h>

#include <string>

#include "pamctl/error.hpp"
#include "pamctl/study/campaign.hpp"

using namespace pamctl;

namespace {

std::string refusal(const std::string& text, const CampaignCheck& check) {
  try {
    (void)parse_campaign(text, "bad.yaml", ".", check);
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

const std::string kHead = "name: chk\nbase: paper-steps\nseed: 1\nsamples: 1\n";

}  // namespace

TEST(CampaignCheck, ThreadsGiveTheFirstComplaintInControllerOrder) {
  // Every controller refuses the key; the message names the first controller of the list.
  const std::string text = kHead +
                           "controllers: [sta, smc, pid, eafsmc, fsmc]\nparameters:\n"
                           "  - {path: controller.no_such_gain, uniform: [1, 2]}\n";
  const std::string one = refusal(text, {1, true});
  EXPECT_NE(one.find("bad.yaml:"), std::string::npos) << one;
  EXPECT_NE(one.find("controller.no_such_gain"), std::string::npos) << one;
  EXPECT_NE(one.find("(controller sta)"), std::string::npos) << one;
  for (const unsigned threads : {2u, 3u, 0u})
    for (int again = 0; again < 3; ++again) EXPECT_EQ(refusal(text, {threads, true}), one) << threads;
}

TEST(CampaignCheck, RefusedSetNamesItsLineOnAnyThreadCount) {
  const std::string text = kHead + "controllers: [pid, smc]\nset: {controller.no_such_gain: 1}\n";
  const std::string one = refusal(text, {1, true});
  EXPECT_EQ(one.rfind("bad.yaml:6: key 'set' (controller pid): ", 0), 0u) << one;
  EXPECT_EQ(refusal(text, {2, true}), one);
}

TEST(CampaignCheck, CopyOfACheckedCampaignSkipsIt) {
  // What the MPI ranks read (rank 0 has checked the same text): no scenario read of the support.
  const std::string text = kHead + "controllers: [smc]\nparameters:\n  - {path: sensors.delay, uniform: [0, 3]}\n";
  EXPECT_NE(refusal(text, {1, true}).find("a value inside = 1.5"), std::string::npos);
  EXPECT_EQ(refusal(text, {1, false}), "accepted");
  // Keys and values the reader itself checks are still refused without it.
  EXPECT_NE(refusal(kHead + "controllers: [smc]\nfoo: 1\n", {1, false}).find("unknown key 'foo'"), std::string::npos);
}
